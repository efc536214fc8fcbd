//! `cgrail sweep --sbatch` on a real one-node Slurm cluster (`.ci/slurm-up`):
//! the array job writes the local sweep's recordings byte for byte, and a
//! task cancelled with `scancel` mid-run is finished by submitting the same
//! script again, with nothing lost, duplicated or left behind.
//!
//! Without `sbatch` the test is skipped with a message, unless `CI=true` or
//! `CGRAIL_REQUIRE_SLURM=1`, where it fails ([`crate::util::SLURM`]).

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::util::{SLURM, TempDir, cgrail, files, succeed};

/// The longest any one Slurm step of this test may take.
const WAIT: Duration = Duration::from_secs(90);

/// Whether a Slurm cluster answers; `None` (with the reason printed) when
/// the test should be skipped, a panic when it is required.
fn slurm_or_skip() -> Option<()> {
    let reason = match Command::new("sbatch").arg("--version").output() {
        Err(e) => format!("sbatch cannot be run ({e})"),
        Ok(o) if !o.status.success() => format!(
            "sbatch --version failed: {}",
            String::from_utf8_lossy(&o.stderr)
        ),
        Ok(_) => match Command::new("scontrol").arg("ping").output() {
            Ok(o) if String::from_utf8_lossy(&o.stdout).contains("UP") => return Some(()),
            Ok(o) => format!(
                "scontrol ping does not find slurmctld up: {}{}",
                String::from_utf8_lossy(&o.stdout),
                String::from_utf8_lossy(&o.stderr)
            ),
            Err(e) => format!("scontrol cannot be run ({e})"),
        },
    };
    SLURM.skip(&reason);
    None
}

/// The sweep of this test: 2 systems x 3 seeds x 300 trials.
const SWEEP: [&str; 9] = [
    "sweep",
    "--systems",
    "bandit,c-grail",
    "--seeds",
    "0..3",
    "--trials",
    "300",
    "--checkpoint-every",
    "100",
];

fn names(v: &[(String, Vec<u8>)]) -> Vec<&str> {
    v.iter().map(|(n, _)| n.as_str()).collect()
}

/// The tasks' logs in `dir`, for failure messages.
fn logs(dir: &Path) -> String {
    files(dir, ".log")
        .into_iter()
        .map(|(n, b)| format!("--- {n}\n{}", String::from_utf8_lossy(&b)))
        .collect()
}

/// `sbatch --wait FILE` under a job name of its own, bounded by [`WAIT`]
/// (the job is cancelled on timeout); its output.
fn sbatch_wait(script: &Path, name: &str, dir: &Path) -> std::process::Output {
    let mut child = Command::new("sbatch")
        .args(["--wait", "--parsable", "--job-name", name])
        .arg(script)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > WAIT {
            let _ = child.kill();
            let queue = Command::new("squeue").output().unwrap();
            let _ = Command::new("scancel").args(["--name", name]).status();
            panic!(
                "the array job {name} did not finish within {WAIT:?}; squeue:\n{}\n{}",
                String::from_utf8_lossy(&queue.stdout),
                logs(dir)
            );
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "sbatch --wait {} failed: {}\n{}",
        script.display(),
        String::from_utf8_lossy(&out.stderr),
        logs(dir)
    );
    out
}

/// Wait until Slurm no longer lists job `id` (its processes have ended).
fn wait_gone(id: &str) {
    let start = Instant::now();
    loop {
        let out = Command::new("squeue")
            .args(["-h", "-j", id, "-o", "%i %T"])
            .output()
            .unwrap();
        if !out.status.success() || out.stdout.iter().all(u8::is_ascii_whitespace) {
            return;
        }
        assert!(
            start.elapsed() < WAIT,
            "job {id} still listed {WAIT:?} after scancel: {}",
            String::from_utf8_lossy(&out.stdout)
        );
        std::thread::sleep(Duration::from_millis(100));
    }
}

fn summarize(dir: &Path) -> String {
    let out = succeed(
        cgrail()
            .arg("summarize")
            .arg(dir)
            .args(["--format", "json"]),
    );
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn an_sbatch_array_job_gives_the_local_sweep_and_finishes_after_scancel() {
    if slurm_or_skip().is_none() {
        return;
    }
    let t = TempDir::new("slurm");
    let local = t.path("local");
    succeed(cgrail().args(SWEEP).arg("-o").arg(&local));
    let want = files(&local, ".mcap");
    assert_eq!(want.len(), 6, "{:?}", names(&want));

    // The script, one task per recording; writing it runs nothing.
    let dir = t.path("slurm");
    let script = t.path("sweep.sh");
    succeed(
        cgrail()
            .args(SWEEP)
            .arg("-o")
            .arg(&dir)
            .arg("--sbatch")
            .arg(&script),
    );
    let text = std::fs::read_to_string(&script).unwrap();
    for line in [
        "#SBATCH --array=0-5",
        "#SBATCH --cpus-per-task=1",
        "#SBATCH --time=0:10:00",
    ] {
        assert!(text.lines().any(|l| l == line), "no {line:?} in\n{text}");
    }
    assert!(
        text.contains(&format!("exec {} sweep", env!("CARGO_BIN_EXE_cgrail"))),
        "{text}"
    );
    assert!(std::fs::read_dir(&dir).unwrap().next().is_none());

    let name = format!("cgrail-test-{}", std::process::id());
    let started = Instant::now();
    sbatch_wait(&script, &name, &dir);
    eprintln!("slurm: 6 tasks in {:.1?}", started.elapsed());
    let got = files(&dir, ".mcap");
    assert_eq!(names(&got), names(&want), "{}", logs(&dir));
    for ((n, a), (_, b)) in got.iter().zip(&want) {
        assert!(a == b, "{n} from Slurm differs from the local sweep's");
    }
    assert_eq!(files(&dir, ".log").len(), 6, "one log per task");
    assert!(files(&dir, ".tmp").is_empty());
    let (d, l) = (dir.to_str().unwrap(), local.to_str().unwrap());
    assert_eq!(summarize(&dir).replace(d, l), summarize(&local));

    // One task for the whole sweep, cancelled once it has finished a
    // recording, then the same script again.
    let cut = t.path("cut");
    let script = t.path("cut.sh");
    succeed(
        cgrail()
            .args(SWEEP)
            .arg("-o")
            .arg(&cut)
            .args(["--tasks", "1", "--sbatch"])
            .arg(&script),
    );
    let out = succeed(
        Command::new("sbatch")
            .args(["--parsable", "--job-name", &name])
            .arg(&script),
    );
    let id = String::from_utf8(out.stdout).unwrap().trim().to_string();
    let start = Instant::now();
    while files(&cut, ".mcap").is_empty() {
        assert!(
            start.elapsed() < WAIT,
            "job {id} wrote no recording in {WAIT:?}\n{}",
            logs(&cut)
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    succeed(Command::new("scancel").arg(&id));
    wait_gone(&id);
    let left = files(&cut, ".mcap");
    let complete = left
        .iter()
        .filter(|(n, _)| cgrail::record::read(&cut.join(n)).unwrap().is_complete())
        .count();
    assert!(
        (1..6).contains(&complete),
        "the cancelled task left {complete} complete recordings, not a part of the 6\n{}",
        logs(&cut)
    );
    let tmp = files(&cut, ".tmp").len();
    eprintln!(
        "slurm: scancel left {complete} complete and {} interrupted of 6 recordings, {tmp} cut .tmp file(s)",
        left.len() - complete
    );
    sbatch_wait(&script, &name, &cut);
    let got = files(&cut, ".mcap");
    assert_eq!(names(&got), names(&want), "{}", logs(&cut));
    for ((n, a), (_, b)) in got.iter().zip(&want) {
        assert!(
            a == b,
            "{n} after scancel and resubmission differs from the local sweep's"
        );
    }
    assert!(
        files(&cut, ".tmp").is_empty(),
        "{:?}",
        names(&files(&cut, ".tmp"))
    );
    assert_eq!(files(&cut, ".log").len(), 2, "one log per submission");
}
