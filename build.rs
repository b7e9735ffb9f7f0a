// Rebuild when the PGO profile that tools/pgo/rustc-wrapper hands rustc changes (cargo does not
// know about files a wrapper reads).
fn main() {
    println!("cargo:rerun-if-changed=pgo/neumann.profdata");
    println!("cargo:rerun-if-changed=build.rs");
}
