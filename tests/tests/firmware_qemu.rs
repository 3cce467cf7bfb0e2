//! The firmware reproduces the host's f32 digests bit for bit.
//!
//! Builds `ringnet-firmware` for `thumbv7em-none-eabihf` (release, in the shared target dir),
//! runs it on QEMU's `mps2-an386` (Cortex-M4F) with semihosting, decodes its defmt output with
//! `defmt-print`, and compares the line
//!
//! ```text
//! digest=0x0123456789abcdef steps=1000 precision=f32
//! ```
//!
//! with `ringnet_core_f32::demo::reference_digest(steps)` computed here on the host.
//!
//! The coarse twin's timing binary (`ringnet-twin-timing`) runs under `-icount` and is held to
//! its instruction bound per step, and to the host's digest, as the link twin's
//! (`ringnet-link-twin`) is; the mesh-panel twin's binary (`ringnet-mesh-twin`) logs the
//! same `digest=` line for `demo::mesh_twin_digest(steps)`.
//!
//! Needs `qemu-system-arm`, `defmt-print` and the `thumbv7em-none-eabihf` target; `.ci/run`
//! installs all three. A missing tool is a failure, not a skip.

use std::io::{ErrorKind, Read};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

const TARGET: &str = "thumbv7em-none-eabihf";
const QEMU: &str = "qemu-system-arm";
const DEFMT_PRINT: &str = "defmt-print";
/// Seconds QEMU may run before `timeout` kills it (the monitoring firmware's run takes about
/// 3 s; the twin's timing run 12 s alone under `-icount`, the mesh twin 13 s, up to three
/// times that while other QEMUs share the cores under `cargo test`).
const QEMU_TIMEOUT_S: &str = "120";

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ has a parent")
        .to_path_buf()
}

/// Panics with install instructions unless `tool --version` can be started.
fn require_tool(tool: &str) {
    match Command::new(tool).arg("--version").output() {
        Ok(_) => {}
        Err(e) if e.kind() == ErrorKind::NotFound => panic!(
            "`{tool}` is not on PATH: this test runs the firmware under QEMU and needs \
             qemu-system-arm and defmt-print. Run `bash .ci/run` once (it installs them: \
             `apt-get install qemu-system-arm`, `cargo install --locked defmt-print`), \
             or install them yourself."
        ),
        Err(e) => panic!("cannot start `{tool}`: {e}"),
    }
}

/// Builds the firmware like `cargo fw` does and returns the path of the monitoring firmware's
/// ELF.
fn build_firmware() -> PathBuf {
    build_firmware_bin("ringnet-firmware")
}

/// Builds the firmware crate like `cargo fw` does and returns the path of its binary `bin`
/// (from cargo's JSON messages, so any target-dir setting is honoured).
fn build_firmware_bin(bin: &str) -> PathBuf {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_string());
    let output = Command::new(cargo)
        .current_dir(workspace_root())
        .args([
            "build",
            "-p",
            "ringnet-firmware",
            "--release",
            "--target",
            TARGET,
        ])
        .arg("--message-format=json-render-diagnostics")
        .stderr(Stdio::inherit())
        .output()
        .expect("start cargo to build the firmware");
    assert!(
        output.status.success(),
        "firmware build failed ({}); is the target installed? `rustup target add {TARGET}` \
         (or run `bash .ci/run`)",
        output.status
    );
    let stdout = String::from_utf8(output.stdout).expect("cargo's JSON is UTF-8");
    stdout
        .lines()
        .filter(|l| l.contains(r#""reason":"compiler-artifact""#))
        .filter(|l| l.contains(&format!(r#""name":"{bin}""#)))
        .find_map(|l| json_string_field(l, "executable"))
        .map(PathBuf::from)
        .unwrap_or_else(|| panic!("cargo reported no {bin} executable"))
}

/// The value of `"key":"value"` in one line of cargo's JSON (paths need no unescaping on the
/// hosts this runs on; a backslash is unescaped anyway).
fn json_string_field(line: &str, key: &str) -> Option<String> {
    let pat = format!("\"{key}\":\"");
    let start = line.find(&pat)? + pat.len();
    let mut value = String::new();
    let mut chars = line[start..].chars();
    while let Some(c) = chars.next() {
        match c {
            '"' => return Some(value),
            '\\' => value.push(chars.next()?),
            c => value.push(c),
        }
    }
    None
}

/// Runs the ELF under QEMU piped into defmt-print; returns the decoded text.
fn run_on_qemu(elf: &Path) -> String {
    run_on_qemu_with(elf, &[])
}

/// [`run_on_qemu`] with extra QEMU arguments.
fn run_on_qemu_with(elf: &Path, extra: &[&str]) -> String {
    let mut qemu = Command::new("timeout")
        .arg(QEMU_TIMEOUT_S)
        .arg(QEMU)
        .args(["-cpu", "cortex-m4", "-machine", "mps2-an386", "-nographic"])
        .args(extra)
        .args(["-semihosting-config", "enable=on,target=native", "-kernel"])
        .arg(elf)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .spawn()
        .expect("start `timeout qemu-system-arm`");
    let frames = qemu.stdout.take().expect("QEMU's stdout is piped");
    let mut decoder = Command::new(DEFMT_PRINT)
        .arg("-e")
        .arg(elf)
        .arg("stdin")
        .stdin(frames)
        .stdout(Stdio::piped())
        .spawn()
        .expect("start defmt-print");
    let mut text = String::new();
    decoder
        .stdout
        .take()
        .expect("defmt-print's stdout is piped")
        .read_to_string(&mut text)
        .expect("read defmt-print's output");
    let qemu_status = qemu.wait().expect("wait for QEMU");
    let decoder_status = decoder.wait().expect("wait for defmt-print");
    assert!(
        qemu_status.code() != Some(124),
        "QEMU ran past {QEMU_TIMEOUT_S} s and was killed; output so far:\n{text}"
    );
    assert!(
        qemu_status.success(),
        "firmware exited with failure ({qemu_status}); output:\n{text}"
    );
    assert!(
        decoder_status.success(),
        "defmt-print failed ({decoder_status}); output:\n{text}"
    );
    text
}

/// The text after `key` in `line`, up to the next whitespace.
fn field<'a>(line: &'a str, key: &str) -> &'a str {
    let start = line
        .find(key)
        .unwrap_or_else(|| panic!("no `{key}` in line {line:?}"))
        + key.len();
    line[start..].split_whitespace().next().unwrap_or("")
}

/// The first line of the firmware's log `text` that contains `prefix`.
fn line_with(text: &str, prefix: &str) -> String {
    text.lines()
        .find(|l| l.contains(prefix))
        .unwrap_or_else(|| panic!("no `{prefix}` line in the output:\n{text}"))
        .to_string()
}

/// The field `key` of `line` as a number (decimal, or hexadecimal after `0x`).
fn number(line: &str, key: &str) -> u64 {
    let text = field(line, key);
    let parsed = match text.strip_prefix("0x") {
        Some(hex) => u64::from_str_radix(hex, 16),
        None => text.parse(),
    };
    parsed.unwrap_or_else(|e| panic!("bad {key} {text:?} in {line:?}: {e}"))
}

/// Parses `digest=0x… steps=N precision=P` out of the firmware's log.
fn parse_digest_line(text: &str) -> (u64, u32, String) {
    let line = text
        .lines()
        .find(|l| l.contains("digest="))
        .unwrap_or_else(|| panic!("no `digest=` line in the firmware output:\n{text}"));
    let field = |key: &str| field(line, key);
    let hex = field("digest=");
    let digest = u64::from_str_radix(hex.trim_start_matches("0x"), 16)
        .unwrap_or_else(|e| panic!("bad digest {hex:?} in {line:?}: {e}"));
    let steps = field("steps=")
        .parse()
        .unwrap_or_else(|e| panic!("bad steps in {line:?}: {e}"));
    (digest, steps, field("precision=").to_string())
}

#[test]
fn firmware_digest_matches_host_f32_digest() {
    require_tool(QEMU);
    require_tool(DEFMT_PRINT);
    let elf = build_firmware();
    let text = run_on_qemu(&elf);
    let (digest, steps, precision) = parse_digest_line(&text);

    assert_eq!(precision, ringnet_core_f32::real::PRECISION);
    assert!(steps > 0, "the firmware ran no steps");
    let host = ringnet_core_f32::demo::reference_digest(steps).expect("host reference model");
    assert_eq!(
        digest, host,
        "firmware (Cortex-M4F, QEMU) digest {digest:#018x} != host f32 digest {host:#018x} \
         after {steps} steps; firmware output:\n{text}"
    );
}

/// Bound on the coarse twin's worst step after the first, in instructions (measured
/// 2026-12-23: 230,400, step 14,924, rustc 1.95 release build): 30 % above the measured figure,
/// room for compiler and code drift, well below what would change the twin's real-time factor
/// story in `docs/hil.md`.
const TWIN_WORST_STEP_BOUND: u64 = 300_000;
/// Bound on the twin's first step (set-up: contact laws, shapes, the first neighbour list), in
/// instructions (measured 357,080), with the same 30 %.
const TWIN_FIRST_STEP_BOUND: u64 = 465_000;

/// The coarse twin (`demo::build_coarse`) on the Cortex-M4F under `qemu -icount shift=0`
/// (1 ns of virtual time per instruction; SysTick at 25 MHz: 40 instructions a tick): its
/// digest after the whole impact equals the host's f32 digest, the tick check's loop of
/// 200,000 instructions reads 5,000 ticks (so ticks × 40 are instructions), and no step's
/// instruction count passes its bound ([`TWIN_WORST_STEP_BOUND`], [`TWIN_FIRST_STEP_BOUND`]).
#[test]
fn coarse_twin_matches_the_host_and_stays_within_its_instruction_bound() {
    require_tool(QEMU);
    require_tool(DEFMT_PRINT);
    let elf = build_firmware_bin("ringnet-twin-timing");
    let text = run_on_qemu_with(&elf, &["-icount", "shift=0"]);
    let check = line_with(&text, "tick_check");
    assert_eq!(
        number(&check, "ticks=") * 40,
        number(&check, "loop_instructions="),
        "SysTick does not count 40 instructions a tick under -icount shift=0: {check}"
    );
    let twin = line_with(&text, "coarse_twin");
    let steps = number(&twin, "steps=") as u32;
    let host = ringnet_core_f32::demo::coarse_digest(steps).expect("host coarse twin");
    assert_eq!(
        number(&twin, "digest="),
        host,
        "firmware coarse twin digest differs from the host's f32 digest {host:#018x}: {twin}"
    );
    let worst = number(&twin, "worst_step_ticks=") * 40;
    let first = number(&twin, "first_step_ticks=") * 40;
    assert!(
        worst <= TWIN_WORST_STEP_BOUND,
        "the twin's worst step takes {worst} instructions, bound {TWIN_WORST_STEP_BOUND}: {twin}"
    );
    assert!(
        first <= TWIN_FIRST_STEP_BOUND,
        "the twin's first step takes {first} instructions, bound {TWIN_FIRST_STEP_BOUND}: {twin}"
    );
}

/// The mesh-panel twin (`demo::mesh_twin_digest`: a 1 m × 1 m DT wire mesh stretched across
/// the pattern past its wires' yield, `docs/hil.md`) on the Cortex-M4F: its digest equals the
/// host's f32 digest, and its storage, on the stack, left part of the RAM untouched (the
/// stack did not run into the static data). About 13 s of QEMU.
#[test]
fn mesh_twin_matches_the_host_f32_digest() {
    require_tool(QEMU);
    require_tool(DEFMT_PRINT);
    let elf = build_firmware_bin("ringnet-mesh-twin");
    let text = run_on_qemu(&elf);
    let (digest, steps, precision) = parse_digest_line(&text);
    assert_eq!(precision, ringnet_core_f32::real::PRECISION);
    assert_eq!(steps, ringnet_core_f32::demo::MESH_TWIN_STEPS);
    // The twin's storage (1.3 MB) lives on the stack, above a test thread's default 2 MiB.
    let host = std::thread::Builder::new()
        .stack_size(16 << 20)
        .spawn(move || ringnet_core_f32::demo::mesh_twin_digest(steps))
        .expect("spawn the host twin's thread")
        .join()
        .expect("the host twin's thread panicked")
        .expect("host mesh twin");
    assert_eq!(
        digest, host,
        "firmware (Cortex-M4F, QEMU) mesh twin digest {digest:#018x} != host f32 digest \
         {host:#018x} after {steps} steps; firmware output:\n{text}"
    );
    let stack = text
        .lines()
        .find(|l| l.starts_with("stack twin="))
        .unwrap_or_else(|| panic!("no `stack twin=` line in the output:\n{text}"));
    assert!(
        number(stack, "free_left=") > 0,
        "the twin's stack reached the static data: {stack}"
    );
}

#[test]
fn parses_the_digest_line() {
    let (d, s, p) = parse_digest_line("junk\ndigest=0x00000000000000ff steps=12 precision=f32\n");
    assert_eq!((d, s, p.as_str()), (0xff, 12, "f32"));
    assert_eq!(
        json_string_field(r#"{"executable":"/a/b\\c","x":1}"#, "executable").as_deref(),
        Some(r"/a/b\c")
    );
}

/// Bounds on the link twin's worst step after the first and on its mean step, in
/// instructions (measured 2026-12-25: 137,000 at step 2,934 and 41,320; rustc 1.95 release
/// build): 30 % above the measured figures, as the coarse twin's.
const LINK_TWIN_WORST_STEP_BOUND: u64 = 178_000;
const LINK_TWIN_MEAN_STEP_BOUND: u64 = 53_700;

/// The link twin (`demo::build_link_twin`: a 2 × 2 net of link rings, ring loops through
/// shared nodes, struck by a ball) on the Cortex-M4F under `qemu -icount shift=0` (40
/// instructions a tick, checked by the coarse twin's test): its digest after the impact
/// equals the host's f32 digest, and its worst and mean steps stay within their bounds.
#[test]
fn link_twin_matches_the_host_and_stays_within_its_instruction_bound() {
    require_tool(QEMU);
    require_tool(DEFMT_PRINT);
    let elf = build_firmware_bin("ringnet-link-twin");
    let text = run_on_qemu_with(&elf, &["-icount", "shift=0"]);
    let twin = line_with(&text, "link_twin digest=");
    let steps = number(&twin, "steps=") as u32;
    assert_eq!(steps, ringnet_core_f32::demo::LINK_TWIN_STEPS);
    let host = ringnet_core_f32::demo::link_twin_digest(steps).expect("host link twin");
    assert_eq!(
        number(&twin, "digest="),
        host,
        "firmware link twin digest differs from the host's f32 digest {host:#018x}: {twin}"
    );
    let worst = number(&twin, "worst_step_ticks=") * 40;
    let mean = number(&twin, "mean_step_ticks=") * 40;
    assert!(
        worst <= LINK_TWIN_WORST_STEP_BOUND,
        "the link twin's worst step takes {worst} instructions, bound \
         {LINK_TWIN_WORST_STEP_BOUND}: {twin}"
    );
    assert!(
        mean <= LINK_TWIN_MEAN_STEP_BOUND,
        "the link twin's mean step takes {mean} instructions, bound \
         {LINK_TWIN_MEAN_STEP_BOUND}: {twin}"
    );
}
