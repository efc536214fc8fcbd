//! The determinism contract across CPU feature sets: glibc picks its `exp`,
//! `sin`, `log` code by CPU (FMA or not), so any transcendental that slipped
//! past `libm` would change the bytes when those features are hidden. A run
//! with AVX2 and FMA hidden from glibc must give the same file, byte for
//! byte, as a normal run. (Checked: replacing one `libm::exp` of the RBF by
//! `f64::exp` makes this test fail on an x86-64 CPU with FMA. On a CPU
//! without those features both runs take the same code path.)

use crate::util::{TempDir, cgrail};

#[test]
fn hiding_fma_and_avx2_from_glibc_changes_no_byte() {
    let t = TempDir::new("determinism-fma");
    let mut files = Vec::new();
    for (name, tunables) in [
        ("plain.mcap", None),
        ("no-fma.mcap", Some("glibc.cpu.hwcaps=-AVX2,-FMA")),
    ] {
        let path = t.path(name);
        let mut cmd = cgrail();
        cmd.args([
            "record",
            "--system",
            "c-grail",
            "--seed",
            "5",
            "--trials",
            "120",
            "--checkpoint-every",
            "50",
            "-o",
        ])
        .arg(&path);
        if let Some(v) = tunables {
            cmd.env("GLIBC_TUNABLES", v);
        }
        let out = cmd.output().unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        files.push(std::fs::read(&path).unwrap());
    }
    assert!(
        files[0] == files[1],
        "the recording depends on the CPU's FMA/AVX2 code paths"
    );
}

/// The experts' dot products run as plain loops or with AVX2 + FMA (the
/// default where the CPU has them); `CGRAIL_KERNEL=plain` forces the plain
/// loops. Both must give the same recording, byte for byte, and so must the plain loops
/// with FMA hidden from glibc (their `f64::mul_add` then runs glibc's
/// software fma). (On a CPU without AVX2 the runs take the plain path.)
#[test]
fn every_expert_kernel_gives_the_same_bytes() {
    let t = TempDir::new("determinism-kernel");
    let mut files = Vec::new();
    for (level, tunables) in [
        ("plain", None),
        ("avx2", None),
        ("plain", Some("glibc.cpu.hwcaps=-AVX2,-FMA")),
    ] {
        let name = match tunables {
            Some(_) => format!("{level} (FMA hidden from glibc)"),
            None => level.to_string(),
        };
        let path = t.path(&format!("{}.mcap", files.len()));
        let mut cmd = cgrail();
        cmd.args([
            "record",
            "--system",
            "c-transfer",
            "--seed",
            "3",
            "--trials",
            "150",
            "-o",
        ])
        .arg(&path)
        .env("CGRAIL_KERNEL", level);
        if let Some(v) = tunables {
            cmd.env("GLIBC_TUNABLES", v);
        }
        let out = cmd.output().unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        files.push((name, std::fs::read(&path).unwrap()));
    }
    for (name, bytes) in &files[1..] {
        assert!(
            bytes == &files[0].1,
            "the {name} kernel changed the recording"
        );
    }
}
