s|(`\.\./shared/MITSUBA\.md` §1–5)|(`docs/conventions.md` §1–3)|
s|The conventions of the shared `MITSUBA\.md` (`\.\./shared/MITSUBA\.md` from$|The conventions of `docs/conventions.md` (§n = its sections) that|
s|MITSUBA\.md (\.\./shared/MITSUBA\.md from the repository root); the comments cite its sections (§)$|docs/conventions.md (in this repository); the comments cite its numbered|
s|those of \.\./shared/MITSUBA\.md §5\.|those of docs/conventions.md §3.2–3.4 and §6.4.|
s|(MITSUBA\.md §4\.3 quotes a rendered$|(docs/conventions.md §3.8: older notes quoted a rendered|
s|(MITSUBA\.md §2, §4\.3)|(docs/conventions.md §2.1, §3.3)|
s|(MITSUBA\.md §2–3)|(docs/conventions.md §2, §8, §11)|
s|(MITSUBA\.md pitfall 8)|(docs/conventions.md §6.5)|
s|(MITSUBA\.md pitfall 7)\. Sellmeier|(docs/conventions.md §6.4). Sellmeier|
s|spectra: MITSUBA\.md pitfall 5)|spectra: docs/conventions.md §3.2)|
s|MITSUBA\.md pitfall 7: the default bk7/air|docs/conventions.md §6.4: the default bk7/air|
s|MITSUBA\.md §1: pdf(360)|docs/conventions.md §1.3: pdf(360)|
s|MITSUBA\.md §1: u=0\.1 gave|docs/conventions.md §1.2: u=0.1 gave|
s|Radziszewski et al\. (MITSUBA\.md §1)|Radziszewski et al. (docs/conventions.md §1.3)|
s|wavelength density (MITSUBA\.md §1):|wavelength density (docs/conventions.md §1.3):|
s|stratified by shifting (MITSUBA\.md §1)\.|stratified by shifting (docs/conventions.md §1.2).|
s|MITSUBA\.md §2: a unit spectrum gives|docs/conventions.md §2.4: a unit spectrum gives|
s|MITSUBA\.md §2: ȳ(555)|docs/conventions.md §2.1: ȳ(555)|
s|MITSUBA\.md §2: D65 scaled to 1|docs/conventions.md §2.4: D65 scaled to 1|
s|MITSUBA\.md §2: XYZ = (1\.00108|docs/conventions.md §2.4: XYZ = (1.00108|
s|ȳ, whose own integral is 106\.857; see MITSUBA\.md §2)|ȳ, whose own integral is 106.857; see docs/conventions.md §2.2)|
s|x̄ȳz̄(λ)` (MITSUBA\.md §2): the 5 nm table|x̄ȳz̄(λ)` (docs/conventions.md §2.1): the 5 nm table|
s|CIE normalisation (MITSUBA\.md §2)\.|CIE normalisation (docs/conventions.md §2.4).|
s|Mitsuba 3 conventions (MITSUBA\.md §3): pixel|Mitsuba 3 conventions (docs/conventions.md §8): pixel|
s|MITSUBA\.md §3: w(0\.5)|docs/conventions.md §8.4: w(0.5)|
s|Spectrum roles (MITSUBA\.md §4\.1):|Spectrum roles (docs/conventions.md §3.1):|
s|MITSUBA\.md §4\.2: scale|docs/conventions.md §3.6: scale|
s|Two checks (MITSUBA\.md §4\.2):|Two checks (docs/conventions.md §3.6, §3.7):|
s|`rgb2spec_fetch` does (MITSUBA\.md §4\.2)|`rgb2spec_fetch` does (docs/conventions.md §3.7)|
s|λ in nm (MITSUBA\.md §4\.2)\.|λ in nm (docs/conventions.md §3.5).|
s|(MITSUBA\.md §4\.2): components are clamped|(docs/conventions.md §3.7): components are clamped|
s|MITSUBA\.md §4\.3: ∫ D65_norm|docs/conventions.md §3.3: ∫ D65_norm|
s|with a colour, MITSUBA\.md §4\.3):|with a colour, docs/conventions.md §3.8):|
s|silently (MITSUBA\.md §4\.4); give |silently (docs/conventions.md §3.9); give |
s|absolute units (MITSUBA\.md §5)\.|absolute units (docs/conventions.md §3.4).|
s|MITSUBA\.md §5: at 5000 K|docs/conventions.md §3.4: at 5000 K|
s|MITSUBA\.md §5: eval at 380|docs/conventions.md §3.2: eval at 380|
s|tabulated spectrum (MITSUBA\.md §5):|tabulated spectrum (docs/conventions.md §3.2):|
s|Mitsuba 3 (MITSUBA\.md §6): a delta light|Mitsuba 3 (docs/conventions.md §4): a delta light|
s|Sidedness (MITSUBA\.md §7):|Sidedness (docs/conventions.md §5.6):|
s|Normals (MITSUBA\.md §8):|Normals (docs/conventions.md §5.1):|
s|Mitsuba's conventions (MITSUBA\.md §9)\.|Mitsuba's conventions (docs/conventions.md §9).|
s|MITSUBA\.md §9: a 64×32 film|docs/conventions.md §9.1: a 64×32 film|
s|normalize(target − origin) (MITSUBA\.md §9)\.|normalize(target − origin) (docs/conventions.md §9.2).|
s|0\.95)` (MITSUBA\.md §10)\.|0.95)` (docs/conventions.md §7.2).|
s|^the repository root; §n = its sections, Pn = its pitfalls) it enforces:$|the tool enforces:|
s|The conventions it must respect are in the shared$|The conventions it must respect are in|
s|^and pitfalls (P)\.$|sections (§N.M).|
s|rgb = D65-based (§4\.3)|rgb = D65-based (§3.8)|
s|both roles (§4\.2, §4\.3)|both roles (§3.7, §3.8)|
s|emitter semantics, §4\.3)|emitter semantics, §3.8)|
s|silently, pitfall 4)|silently: docs/conventions.md §3.9)|
s|D65-based (Mitsuba §4\.3)|D65-based (docs/conventions.md §3.8)|
s|has no `scale` (P6)\. For|has no `scale` (docs/conventions.md §3.4). For|
s|(P1)|(§3.1)|g
s|(P4)|(§3.9)|g
s|(P6)|(§3.4)|g
s|(P7)|(§6.4)|g
s|(P10)|(§5.3)|g
s|; P10)|; §5.3)|g
s|(P11)|(§8.1)|g
s|(P12)|(§7.1)|g
s|(P14)|(§9.3)|g
s|(P16)|(§11.6)|g
s|\(\.\./shared/\)\{0,1\}MITSUBA\.md\(`\{0,1\}\) §4\.1|docs/conventions.md\2 §3.1|g
s|\(\.\./shared/\)\{0,1\}MITSUBA\.md\(`\{0,1\}\) §4\.2|docs/conventions.md\2 §3.5–3.7|g
s|\(\.\./shared/\)\{0,1\}MITSUBA\.md\(`\{0,1\}\) §4\.3|docs/conventions.md\2 §3.8|g
s|\(\.\./shared/\)\{0,1\}MITSUBA\.md\(`\{0,1\}\) §4\.4|docs/conventions.md\2 §3.9|g
s|\(\.\./shared/\)\{0,1\}MITSUBA\.md\(`\{0,1\}\) §10|docs/conventions.md\2 §7|g
s|\(\.\./shared/\)\{0,1\}MITSUBA\.md\(`\{0,1\}\) §11|docs/conventions.md\2 §11.6|g
s|\(\.\./shared/\)\{0,1\}MITSUBA\.md\(`\{0,1\}\) §12|docs/conventions.md\2 §12.5|g
s|\(\.\./shared/\)\{0,1\}MITSUBA\.md\(`\{0,1\}\) §1|docs/conventions.md\2 §1|g
s|\(\.\./shared/\)\{0,1\}MITSUBA\.md\(`\{0,1\}\) §2|docs/conventions.md\2 §2|g
s|\(\.\./shared/\)\{0,1\}MITSUBA\.md\(`\{0,1\}\) §3|docs/conventions.md\2 §8|g
s|\(\.\./shared/\)\{0,1\}MITSUBA\.md\(`\{0,1\}\) §4|docs/conventions.md\2 §3|g
s|\(\.\./shared/\)\{0,1\}MITSUBA\.md\(`\{0,1\}\) §5|docs/conventions.md\2 §3.2–3.4|g
s|\(\.\./shared/\)\{0,1\}MITSUBA\.md\(`\{0,1\}\) §6|docs/conventions.md\2 §4|g
s|\(\.\./shared/\)\{0,1\}MITSUBA\.md\(`\{0,1\}\) §7|docs/conventions.md\2 §6|g
s|\(\.\./shared/\)\{0,1\}MITSUBA\.md\(`\{0,1\}\) §8|docs/conventions.md\2 §5|g
s|\(\.\./shared/\)\{0,1\}MITSUBA\.md\(`\{0,1\}\) §9|docs/conventions.md\2 §9|g
s|MITSUBA\.md pitfall 18|docs/conventions.md §12.1|g
s|MITSUBA\.md pitfall 17|docs/conventions.md §12.2|g
s|MITSUBA\.md pitfall 16|docs/conventions.md §11.6|g
s|MITSUBA\.md pitfall 15|docs/conventions.md §1.3|g
s|MITSUBA\.md pitfall 14|docs/conventions.md §9|g
s|MITSUBA\.md pitfall 13|docs/conventions.md §4.1|g
s|MITSUBA\.md pitfall 12|docs/conventions.md §7.1|g
s|MITSUBA\.md pitfall 11|docs/conventions.md §8.1|g
s|MITSUBA\.md pitfall 10|docs/conventions.md §5.3|g
s|MITSUBA\.md pitfall 9|docs/conventions.md §5.6|g
s|MITSUBA\.md pitfall 8|docs/conventions.md §6.5|g
s|MITSUBA\.md pitfall 7|docs/conventions.md §6.4|g
s|MITSUBA\.md pitfall 6|docs/conventions.md §3.4|g
s|MITSUBA\.md pitfall 5|docs/conventions.md §3.2|g
s|MITSUBA\.md pitfall 4|docs/conventions.md §3.9|g
s|MITSUBA\.md pitfall 3|docs/conventions.md §3.5–3.8|g
s|MITSUBA\.md pitfall 2|docs/conventions.md §2.2|g
s|MITSUBA\.md pitfall 1|docs/conventions.md §3.1|g
s|\(\.\./shared/\)\{0,1\}MITSUBA\.md|docs/conventions.md|g
