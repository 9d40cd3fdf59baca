//! Every input runs or is refused by name; every output directory is whole.
//!
//! Each test below reproduces one class of defect a fuzzing session found (hangs,
//! studies that accepted invalid input, panics and aborts on counts, mixed output
//! directories, symlinks followed, broken pipes) and checks the behaviour that replaced it.

use std::os::fd::{FromRawFd, OwnedFd};
use std::path::{Path, PathBuf};
use std::process::{Output, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::{bin, flexlink, listing, stderr};

fn scenario(dir: &Path, name: &str, text: &str) -> String {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path.display().to_string()
}

const SHORT: &str = "name = \"short\"\nduration_s = 0.2\n[ampc]\nnp = 200\n";

/// A refusal: exit 2, the message names `what`, no panic, and no output directory.
fn assert_refused(o: &Output, what: &str, out: &Path) {
    assert_eq!(o.status.code(), Some(2), "{}", stderr(o));
    assert!(stderr(o).contains(what), "`{}` lacks `{what}`", stderr(o));
    assert!(!stderr(o).contains("panicked"), "{}", stderr(o));
    assert!(!out.exists(), "{} was created", out.display());
}

#[test]
fn an_overflowing_linearization_is_a_prompt_runtime_error() {
    // Once ~4e9 squarings in the ZOH (a hang); now exit 1 at t = 0 naming the cause.
    let tmp = tempfile::tempdir().unwrap();
    let s = scenario(
        tmp.path(),
        "vf.toml",
        "duration_s = 1.0\n[plant]\nviscous_friction = 1e308\n",
    );
    let o = flexlink(&["run", &s, "--out", tmp.path().join("o").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("linearized model"), "{}", stderr(&o));
    // A sweep over such a point finishes, the point a row with its reason on one line.
    let out = tmp.path().join("sweep");
    let o = flexlink(&[
        "sweep",
        &s,
        "--set",
        "plant.viscous_friction=0.95,1e308",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let md = std::fs::read_to_string(out.join("sweep.md")).unwrap();
    let failed: Vec<&str> = md.lines().filter(|l| l.contains("failed:")).collect();
    assert_eq!(failed.len(), 1, "{md}");
    assert_eq!(
        failed[0].matches('|').count(),
        md.lines().nth(1).unwrap().matches('|').count()
    );
}

#[test]
fn studies_refuse_bad_keys_types_files_and_ranges_before_running() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("study");
    let o = out.to_str().unwrap();
    let bad_file = scenario(tmp.path(), "bad.toml", "[ampc]\nnc = \"many\"\n");
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["sweep", "--set", "plant.dampng_ratio=0,0.1"],
            "dampng_ratio",
        ),
        (vec!["sweep", "--set", "ampc.np=100.0"], "ampc.np"),
        (vec!["sweep", &bad_file, "--set", "ampc.np=100"], "bad.toml"),
        (
            vec!["sweep", "--set", "plant.damping_ratio=-1"],
            "plant.damping_ratio",
        ),
        (
            vec!["montecarlo", "--vary", "plant.rigid_inertya=0.1..0.2"],
            "rigid_inertya",
        ),
        (
            vec![
                "montecarlo",
                &bad_file,
                "--vary",
                "plant.rigid_inertia=0.1..0.2",
            ],
            "bad.toml",
        ),
        (
            vec!["montecarlo", "--vary", "plant.rigid_inertia=-1e308..1e308"],
            "plant.rigid_inertia",
        ),
        (
            vec!["montecarlo", "--vary", "plant.stiffness=1e308+-500%"],
            "plant.stiffness",
        ),
    ];
    for (mut args, what) in cases {
        args.extend(["--samples", "2", "--out", o]);
        if args[0] == "sweep" {
            args.retain(|a| *a != "--samples" && *a != "2");
        }
        assert_refused(&flexlink(&args), what, &out);
    }
}

#[test]
fn integer_keys_are_drawn_as_integers() {
    let tmp = tempfile::tempdir().unwrap();
    let s = scenario(tmp.path(), "s.toml", SHORT);
    let out = tmp.path().join("mc");
    let o = flexlink(&[
        "montecarlo",
        &s,
        "--vary",
        "ampc.np=100..300",
        "--samples",
        "4",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(out.join("montecarlo.csv")).unwrap();
    for row in csv.lines().skip(1) {
        let np: i64 = row.split(',').nth(1).unwrap().parse().expect("an integer");
        assert!((100..=300).contains(&np), "{row}");
        assert!(row.ends_with(','), "the run failed: {row}");
    }
}

#[test]
fn every_count_is_limited_before_memory_is_taken() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("o");
    let o = out.to_str().unwrap();
    let axis = |key: &str| {
        format!(
            "{key}={}",
            (1..=300)
                .map(|v| v.to_string())
                .collect::<Vec<_>>()
                .join(",")
        )
    };
    let (a, b, c) = (
        axis("plant.damping_ratio"),
        axis("ampc.np"),
        axis("ampc.nc"),
    );
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec![
                "montecarlo",
                "--vary",
                "plant.rigid_inertia=0.1..0.2",
                "--samples",
                "18446744073709551615",
            ],
            "--samples",
        ),
        (
            vec![
                "montecarlo",
                "--vary",
                "plant.rigid_inertia=0.1..0.2",
                "--samples",
                "1000000000",
            ],
            "--samples",
        ),
        (
            vec!["sweep", "--set", &a, "--set", &b, "--set", &c],
            "limit",
        ),
        (
            vec!["simulate", "--step", "1e-9", "--duration", "10"],
            "limit",
        ),
        (
            vec!["simulate", "--step", "1e-320", "--duration", "10"],
            "limit",
        ),
    ];
    for (mut args, what) in cases {
        args.extend(["--out", o]);
        let started = Instant::now();
        let result = flexlink(&args);
        assert_refused(&result, what, &out);
        // A refusal comes before any work (generous bound: a loaded CI machine).
        assert!(started.elapsed() < Duration::from_secs(20));
    }
}

#[test]
fn messages_say_what_is_expected_and_stay_printable() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("o");
    let cases: Vec<(String, &str)> = vec![
        (
            "[plant]\nstiffness = \"stiff\"\n".into(),
            "a number or an array of numbers",
        ),
        (
            "[plant]\npreset = \"beam\"\n[plant.beam]\nlength_m = 1e120\n".into(),
            "plant.beam.length_m",
        ),
        (
            "[[disturbance]]\nkind = \"sine\"\namplitude_nm = 0.4\nfrequency_hz = 1e308\n".into(),
            "disturbance[0].frequency_hz",
        ),
        (
            "initial_state = [2000.0, 0.0, 0.0, 0.0]\n".into(),
            "initial_state[0]",
        ),
        ("name = \"a\\u001b[31mred\"\n".into(), "name"),
        (format!("name = \"{}\n", "x".repeat(900_000)), "malformed"),
        (format!("name = \"{}\"\n", "x".repeat(2_000_000)), "limit"),
        (
            "[ampc]\nr_weight = 1e300\nq_weights = [1e-300, 1.0]\nnp = 0\n".into(),
            "ampc.np",
        ),
    ];
    for (text, what) in cases {
        let s = scenario(tmp.path(), "s.toml", &text);
        for cmd in ["check", "run"] {
            let mut args = vec![cmd, &s];
            let o_str = out.to_str().unwrap();
            if cmd == "run" {
                args.extend(["--out", o_str]);
            }
            let o = flexlink(&args);
            assert_refused(&o, what, &out);
            let message = stderr(&o);
            assert!(!message.contains('\u{1b}'), "raw escape in {message:?}");
            assert!(message.len() < 4000, "{} bytes of message", message.len());
            assert!(!message.contains("00000000000000000000"), "{message}");
        }
    }
}

#[test]
fn a_closed_stdout_stops_quietly() {
    let tmp = tempfile::tempdir().unwrap();
    let s = scenario(tmp.path(), "s.toml", SHORT);
    let mut fds = [0; 2];
    // SAFETY: pipe() fills two fresh descriptors, each owned exactly once below.
    assert_eq!(unsafe { libc::pipe(fds.as_mut_ptr()) }, 0);
    let (read_end, write_end) =
        unsafe { (OwnedFd::from_raw_fd(fds[0]), OwnedFd::from_raw_fd(fds[1])) };
    drop(read_end); // `| head -0`: nobody will read
    let o = bin()
        .args(["check", &s])
        .stdout(Stdio::from(write_end))
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stderr(&o).is_empty(), "{}", stderr(&o));
}

/// `flexlink run` of `text` into `out`, with extra flags.
fn run_into(dir: &Path, text: &str, out: &Path, extra: &[&str]) -> Output {
    let s = scenario(dir, "run.toml", text);
    let mut args = vec!["run", &s, "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    flexlink(&args)
}

/// Everything beside `out` that flexlink names after it (staging, lock, set-aside).
fn debris(out: &Path) -> Vec<String> {
    let base = out.file_name().unwrap().to_string_lossy().into_owned();
    listing(out.parent().unwrap())
        .into_iter()
        .filter(|n| n.starts_with(&format!(".{base}.flexlink")))
        .collect()
}

#[test]
fn a_rerun_replaces_the_whole_directory_and_keeps_foreign_files() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    assert!(run_into(tmp.path(), SHORT, &out, &[]).status.success());
    assert!(listing(&out).contains(&"theta.png".to_string()));
    let o = run_into(tmp.path(), SHORT, &out, &["--no-plots"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        listing(&out),
        [
            ".flexlink-manifest",
            "metrics.json",
            "report.html",
            "trajectory.csv"
        ]
    );
    assert!(debris(&out).is_empty(), "{:?}", debris(&out));

    // A file flexlink did not write is never touched; flexlink's own stale files go.
    assert!(run_into(tmp.path(), SHORT, &out, &[]).status.success());
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    assert!(
        run_into(tmp.path(), SHORT, &out, &["--no-plots"])
            .status
            .success()
    );
    assert_eq!(
        listing(&out),
        [
            ".flexlink-manifest",
            "metrics.json",
            "notes.txt",
            "report.html",
            "trajectory.csv"
        ]
    );
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "mine"
    );
    assert!(debris(&out).is_empty(), "{:?}", debris(&out));
}

/// A run long enough to be caught in the middle (about a million samples at np = 10).
const LONG: &str = "name = \"long\"\nduration_s = 1000.0\n[ampc]\nnp = 10\n";

fn staging_dirs(out: &Path) -> Vec<PathBuf> {
    debris(out)
        .into_iter()
        .filter(|n| n.contains("flexlink-stage-"))
        .map(|n| out.parent().unwrap().join(n))
        .collect()
}

#[test]
fn a_killed_run_leaves_the_previous_output_whole_and_no_debris_after_the_next() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    assert!(run_into(tmp.path(), SHORT, &out, &[]).status.success());
    let before: Vec<(String, Vec<u8>)> = listing(&out)
        .into_iter()
        .map(|n| (n.clone(), std::fs::read(out.join(&n)).unwrap()))
        .collect();

    let s = scenario(tmp.path(), "long.toml", LONG);
    let mut child = bin()
        .args(["run", &s, "--out", out.to_str().unwrap()])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Kill it while it writes: once the staged trajectory has started to appear.
    let deadline = Instant::now() + Duration::from_secs(120);
    loop {
        let writing = staging_dirs(&out)
            .iter()
            .any(|d| std::fs::metadata(d.join("trajectory.csv")).is_ok_and(|m| m.len() > 0));
        if writing || Instant::now() > deadline || child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap(); // SIGKILL: no destructor runs
    child.wait().unwrap();

    let after: Vec<(String, Vec<u8>)> = listing(&out)
        .into_iter()
        .map(|n| (n.clone(), std::fs::read(out.join(&n)).unwrap()))
        .collect();
    assert!(before == after, "the previous output changed");
    // The next run into the same directory clears what the killed one left.
    assert!(
        run_into(tmp.path(), SHORT, &out, &["--no-plots"])
            .status
            .success()
    );
    assert!(debris(&out).is_empty(), "{:?}", debris(&out));
}

#[test]
fn a_second_concurrent_run_into_the_same_directory_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let s = scenario(tmp.path(), "long.toml", LONG);
    let mut first = bin()
        .args(["run", &s, "--out", out.to_str().unwrap(), "--no-plots"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(60);
    while staging_dirs(&out).is_empty() && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(2));
    }
    let second = run_into(tmp.path(), SHORT, &out, &[]);
    let first_status = first.wait().unwrap();
    assert_eq!(second.status.code(), Some(2), "{}", stderr(&second));
    assert!(
        stderr(&second).contains("another flexlink run"),
        "{}",
        stderr(&second)
    );
    assert!(first_status.success());
    // What is there is the first run alone.
    assert_eq!(
        listing(&out),
        [
            ".flexlink-manifest",
            "metrics.json",
            "report.html",
            "trajectory.csv"
        ]
    );
    let metrics = std::fs::read_to_string(out.join("metrics.json")).unwrap();
    assert!(metrics.contains("\"long\""), "{metrics}");
}

#[test]
fn planted_symlinks_are_never_followed() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let victim = tmp.path().join("victim");
    std::fs::write(&victim, "precious").unwrap();
    std::os::unix::fs::symlink(&victim, tmp.path().join(".out.flexlink-lock")).unwrap();
    let o = run_into(tmp.path(), SHORT, &out, &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
    // A manifest that is a link to a file is not read as ours, and not written through.
    std::fs::remove_file(tmp.path().join(".out.flexlink-lock")).unwrap();
    std::fs::create_dir(&out).unwrap();
    std::os::unix::fs::symlink(&victim, out.join(".flexlink-manifest")).unwrap();
    let o = run_into(tmp.path(), SHORT, &out, &["--no-plots"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
}

#[test]
fn a_negative_number_is_an_options_value_refused_by_name() {
    // clap alone called `-1` an unknown argument and suggested `-- -1`.
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("o");
    let o = flexlink(&[
        "rig",
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../scenarios/paper_case3.toml"
        ),
        "--duration",
        "-1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_refused(&o, "--duration", &out);
    assert!(
        !stderr(&o).contains("unexpected argument"),
        "{}",
        stderr(&o)
    );
}
