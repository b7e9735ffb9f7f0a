//! What this machine can hold and run, checked before a render starts: memory for the film and
//! the image it writes, and a sane number of worker threads.

/// Bytes of memory this process can still take: the kernel's `MemAvailable`, or less if a
/// cgroup (container, Slurm job) limits the process further. `None` where neither is known.
pub fn available_memory() -> Option<u64> {
    let meminfo = std::fs::read_to_string("/proc/meminfo").ok();
    let available = meminfo.as_deref().and_then(|m| {
        let line = m.lines().find(|l| l.starts_with("MemAvailable:"))?;
        let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
        Some(kb * 1024)
    });
    // cgroup v2: the limit and what the group already uses.
    let read = |f: &str| -> Option<u64> {
        std::fs::read_to_string(format!("/sys/fs/cgroup/{f}"))
            .ok()?
            .trim()
            .parse()
            .ok()
    };
    let cgroup = match (read("memory.max"), read("memory.current")) {
        (Some(max), Some(cur)) => Some(max.saturating_sub(cur)),
        _ => None,
    };
    match (available, cgroup) {
        (Some(a), Some(c)) => Some(a.min(c)),
        (a, c) => a.or(c),
    }
}

/// Refuses a render whose film and output need more memory than is available.
pub fn check_memory(what: &str, bytes: u64) -> Result<(), String> {
    if let Some(avail) = available_memory()
        && bytes > avail
    {
        return Err(format!(
            "{what} needs about {} of memory, more than the {} available",
            neumann::shape::input::bytes(bytes),
            neumann::shape::input::bytes(avail)
        ));
    }
    Ok(())
}

/// Most worker threads `--threads` accepts: far beyond any machine's cores, low enough that
/// the pool starts at once (each thread reserves a stack; spawning 100 000 took 12 s before
/// failing).
pub const MAX_THREADS: usize = 1024;

/// Longest `--time-budget` (seconds): ten years, so that deadlines stay representable.
pub const MAX_TIME_BUDGET: f64 = 3.2e8;
