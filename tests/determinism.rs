//! The determinism contract across CPU feature sets: glibc picks its `exp`,
//! `sin`, `log` code by CPU (FMA or not), so any transcendental that slipped
//! past `libm` would change the bytes when those features are hidden. A run
//! with AVX2 and FMA hidden from glibc must give the same file, byte for
//! byte, as a normal run. (Checked: replacing one `libm::exp` of the RBF by
//! `f64::exp` makes this test fail on an x86-64 CPU with FMA. On a CPU
//! without those features both runs take the same code path.)

use std::path::Path;

use crate::util::{SMALL_PROBE, TempDir, cgrail};

/// The standard output of `cgrail ARGS` run with the environment `env`
/// (which must succeed).
fn run_with_env(args: &[&std::ffi::OsStr], env: &[(&str, &str)]) -> Vec<u8> {
    let mut cmd = cgrail();
    cmd.args(args);
    for (k, v) in env {
        cmd.env(k, v);
    }
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

/// The bytes of `cgrail record ARGS -o PATH` run with the environment `env`.
fn record_with_env(path: &Path, args: &[&str], env: &[(&str, &str)]) -> Vec<u8> {
    let mut all: Vec<&std::ffi::OsStr> = vec!["record".as_ref()];
    all.extend(args.iter().map(|a| std::ffi::OsStr::new(*a)));
    all.extend(["-o".as_ref(), path.as_os_str()]);
    run_with_env(&all, env);
    std::fs::read(path).unwrap()
}

const NO_FMA: (&str, &str) = ("GLIBC_TUNABLES", "glibc.cpu.hwcaps=-AVX2,-FMA");

#[test]
fn hiding_fma_and_avx2_from_glibc_changes_no_byte() {
    let t = TempDir::new("determinism-fma");
    let args = [
        "--system",
        "c-grail",
        "--seed",
        "5",
        "--trials",
        "120",
        "--checkpoint-every",
        "50",
    ];
    let plain = record_with_env(&t.path("plain.mcap"), &args, &[]);
    let no_fma = record_with_env(&t.path("no-fma.mcap"), &args, &[NO_FMA]);
    assert!(
        plain == no_fma,
        "the recording depends on the CPU's FMA/AVX2 code paths"
    );
}

/// The experts' dot products run as plain loops or with AVX2 + FMA (the
/// default where the CPU has them); `CGRAIL_KERNEL=plain` forces the plain
/// loops. Both must give the same recording, byte for byte, and so must the
/// plain loops with FMA hidden from glibc (their `f64::mul_add` then runs
/// glibc's software fma). (On a CPU without AVX2 the runs take the plain
/// path.)
#[test]
fn every_expert_kernel_gives_the_same_bytes() {
    let t = TempDir::new("determinism-kernel");
    let args = ["--system", "c-transfer", "--seed", "3", "--trials", "150"];
    let runs: [(&str, &[(&str, &str)]); 3] = [
        ("plain", &[("CGRAIL_KERNEL", "plain")]),
        ("avx2", &[("CGRAIL_KERNEL", "avx2")]),
        (
            "plain (FMA hidden from glibc)",
            &[("CGRAIL_KERNEL", "plain"), NO_FMA],
        ),
    ];
    let files: Vec<_> = runs
        .iter()
        .enumerate()
        .map(|(i, (name, env))| {
            (
                name,
                record_with_env(&t.path(&format!("{i}.mcap")), &args, env),
            )
        })
        .collect();
    for (name, bytes) in &files[1..] {
        assert!(
            bytes == &files[0].1,
            "the {name} kernel changed the recording"
        );
    }
}

/// `cgrail eval` and `cgrail probe` print the same bytes with FMA and AVX2
/// hidden from glibc and with the plain expert kernel.
#[test]
fn eval_and_probe_do_not_depend_on_cpu_features() {
    let t = TempDir::new("determinism-eval");
    let f = t.path("run.mcap");
    record_with_env(
        &f,
        &["--system", "c-grail", "--seed", "2", "--trials", "300"],
        &[],
    );
    let run = |args: &[&str], env: &[(&str, &str)]| {
        let args: Vec<&std::ffi::OsStr> = args.iter().map(std::ffi::OsStr::new).collect();
        run_with_env(&args, env)
    };
    let path = f.to_str().unwrap();
    let eval = ["eval", path, "--episodes", "2", "--format", "json"];
    let mut probe = vec!["probe", "--format", "json"];
    probe.extend(SMALL_PROBE);
    for args in [&eval[..], &probe[..]] {
        let plain = run(args, &[]);
        assert!(
            plain == run(args, &[NO_FMA]),
            "{} depends on glibc's FMA paths",
            args[0]
        );
        assert!(
            plain == run(args, &[("CGRAIL_KERNEL", "plain"), NO_FMA]),
            "{} depends on the expert kernel",
            args[0]
        );
    }
}
