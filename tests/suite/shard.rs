//! Sharding for a cluster scheduler: the slices, their manifests, `merge` (the same bytes
//! as one machine, every refusal with exit 2), resume per shard, the Monte Carlo.

use crate::common::{dicycle, study_file};
use dicycle::app::{self, Merged};
use dicycle::study::shard::{Manifest, Shard, Source};
use std::path::{Path, PathBuf};

fn tmpdir(name: &str) -> PathBuf {
    crate::common::fresh_dir(&format!("shard-{name}"))
}

const FILES: [&str; 4] = [
    "variants.csv",
    "variants.csv.sha256",
    "study.json",
    "summary.json",
];

fn same_files(a: &Path, b: &Path, files: &[&str]) {
    for f in files {
        let (x, y) = (std::fs::read(a.join(f)), std::fs::read(b.join(f)));
        assert!(
            x.as_ref().unwrap() == y.as_ref().unwrap(),
            "{f} differs between {} and {}",
            a.display(),
            b.display()
        );
    }
}

/// Runs `file` into `dir`, whole or as one shard, through the library as the CLI does,
/// and writes summary.json as the CLI does.
fn sweep_into(file: &Path, dir: &Path, shard: Option<Shard>) {
    let study = app::load_study(file, &[]).unwrap();
    let source = Source {
        file: file.to_path_buf(),
        sets: vec![],
    };
    let swept = app::sweep(app::Sweep {
        study: &study,
        out: Some(dir.to_path_buf()),
        resume: false,
        progress: None,
        keep_rows: false,
        shard: shard.map(|s| (s, source)),
        parquet: false,
    })
    .unwrap();
    if shard.is_none() {
        write_summary(dir, &swept);
    }
}

fn write_summary(dir: &Path, swept: &app::Swept) {
    let json = dicycle::output::sweep_json(swept);
    std::fs::write(dir.join("summary.json"), format!("{json:#}\n")).unwrap();
}

fn merge_into(dirs: &[PathBuf], out: &Path) {
    match app::merge(dirs, out).unwrap() {
        Merged::Sweep { swept, .. } => write_summary(out, &swept),
        Merged::Robustness(_) => panic!("a sweep merges as a sweep"),
    }
}

/// The slices cover the variants once, in order, their sizes within one of each other.
#[test]
fn slices_partition_the_variants() {
    for total in [0u64, 1, 7, 141, 1001] {
        for count in [1u64, 2, 3, 4, 7, 1000, 1003] {
            let mut next = 0;
            let sizes: Vec<u64> = (0..count)
                .map(|index| {
                    let r = Shard { index, count }.range(total);
                    assert_eq!(r.start, next, "{index}/{count} of {total}");
                    next = r.end;
                    r.end - r.start
                })
                .collect();
            assert_eq!(next, total);
            let (lo, hi) = (sizes.iter().min().unwrap(), sizes.iter().max().unwrap());
            assert!(hi - lo <= 1, "{count} shards of {total}: sizes {lo}..{hi}");
        }
    }
}

/// Every bundled study (none refines) sharded 1, 3 and more ways than it has variants,
/// then merged: the same variants.csv, checksums, study.json and summary.json (with the
/// Table 4 bisection, which merge runs) as one run.
#[test]
fn shard_then_merge_is_one_run_on_every_bundled_study() {
    let root = tmpdir("bundled");
    for name in [
        "table4.toml",
        "table5-iteration1.toml",
        "table5-iteration2.toml",
        "table5-recommended.toml",
        "beta-effect.toml",
        "comparison.toml",
    ] {
        let file = study_file(name);
        let total = app::load_study(&file, &[]).unwrap().count();
        let single = root.join(format!("{name}-single"));
        sweep_into(&file, &single, None);
        for count in [1, 3, total + 2] {
            let dirs: Vec<PathBuf> = (0..count)
                .map(|index| {
                    let d = root.join(format!("{name}-{count}-{index}"));
                    sweep_into(&file, &d, Some(Shard { index, count }));
                    d
                })
                .collect();
            let merged = root.join(format!("{name}-{count}-merged"));
            // Any order of the folders.
            let mut given = dirs.clone();
            given.reverse();
            merge_into(&given, &merged);
            same_files(&single, &merged, &FILES);
            dirs.iter()
                .for_each(|d| std::fs::remove_dir_all(d).unwrap());
        }
    }
    let _ = std::fs::remove_dir_all(&root);
}

/// The CLI: four shards of Table 4 merged, and each refusal exits 2 naming the shard.
#[test]
fn merge_refuses_a_missing_a_duplicated_and_a_changed_shard() {
    let root = tmpdir("refuse");
    let file = study_file("table4.toml");
    let f = file.to_str().unwrap();
    let shard = |i: u32, dir: &Path, extra: &[&str]| {
        let s = format!("{i}/4");
        let mut args = vec!["sweep", f, "--shard", &s, "--out", dir.to_str().unwrap()];
        args.extend_from_slice(extra);
        let (code, _, err) = dicycle(&args);
        assert_eq!(code, 0, "{err}");
    };
    let dirs: Vec<PathBuf> = (0..4).map(|i| root.join(format!("s{i}"))).collect();
    for (i, d) in dirs.iter().enumerate() {
        shard(i as u32, d, &[]);
    }
    let out = root.join("merged");
    let merge = |dirs: &[&Path]| {
        let mut args: Vec<&str> = vec!["merge"];
        args.extend(dirs.iter().map(|d| d.to_str().unwrap()));
        args.extend(["--out", out.to_str().unwrap()]);
        dicycle(&args)
    };
    let all: Vec<&Path> = dirs.iter().map(|d| d.as_path()).collect();
    let (code, _, err) = merge(&all);
    assert_eq!(code, 0, "{err}");
    let single = root.join("single");
    let (code, _, err) = dicycle(&["sweep", f, "--out", single.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    same_files(&single, &out, &FILES);

    let (code, _, err) = merge(&[all[0], all[1], all[3]]);
    assert_eq!(code, 2);
    assert!(err.contains("shard 2/4 is missing"), "{err}");
    let (code, _, err) = merge(&[all[0], all[1], all[1], all[2], all[3]]);
    assert_eq!(code, 2);
    assert!(err.contains("shard 1/4 is given twice"), "{err}");
    // Shard 2 rerun on a changed study.
    let changed = root.join("changed");
    shard(2, &changed, &["--set", "vehicle.user_mass=80"]);
    let (code, _, err) = merge(&[all[0], all[1], &changed, all[3]]);
    assert_eq!(code, 2);
    assert!(
        err.contains("changed study") && err.contains("changed"),
        "{err}"
    );
    assert!(err.contains("shard 2/4"), "{err}");
    // A shard that stopped before its last row.
    let mut m = Manifest::read(&dirs[3]).unwrap().unwrap();
    m.complete = false;
    m.write(&dirs[3]).unwrap();
    let (code, _, err) = merge(&all);
    assert_eq!(code, 2);
    assert!(err.contains("shard 3/4 is incomplete"), "{err}");
    // A folder that is no shard.
    let (code, _, err) = merge(&[all[0], all[1], all[2], &single]);
    assert_eq!(code, 2);
    assert!(err.contains("no shard.json"), "{err}");
    let _ = std::fs::remove_dir_all(&root);
}

/// A shard cut short resumes on its own, and the merge is still one run; resuming a
/// folder as another shard is refused.
#[test]
fn resume_works_per_shard() {
    let root = tmpdir("resume");
    let file = study_file("table5-iteration2.toml");
    let f = file.to_str().unwrap();
    let s1 = root.join("s1");
    let run = |shard: &str, dir: &Path, resume: bool| {
        let mut args = vec!["sweep", f, "--shard", shard, "--out", dir.to_str().unwrap()];
        if resume {
            args.push("--resume");
        }
        dicycle(&args)
    };
    assert_eq!(run("1/2", &s1, false).0, 0);
    // As a kill leaves it: the CSV cut inside a row, the manifest not yet complete.
    let csv = s1.join("variants.csv");
    let len = std::fs::metadata(&csv).unwrap().len();
    std::fs::OpenOptions::new()
        .write(true)
        .open(&csv)
        .unwrap()
        .set_len(len / 2)
        .unwrap();
    let mut m = Manifest::read(&s1).unwrap().unwrap();
    m.complete = false;
    m.write(&s1).unwrap();
    let (code, _, err) = run("0/2", &s1, true);
    assert_eq!(code, 2);
    assert!(err.contains("holds shard 1/2, not shard 0/2"), "{err}");
    let (code, _, err) = run("1/2", &s1, true);
    assert_eq!(code, 0, "{err}");
    let s0 = root.join("s0");
    assert_eq!(run("0/2", &s0, false).0, 0);
    let merged = root.join("merged");
    let (code, _, err) = dicycle(&[
        "merge",
        s0.to_str().unwrap(),
        s1.to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let single = root.join("single");
    assert_eq!(
        dicycle(&["sweep", f, "--out", single.to_str().unwrap()]).0,
        0
    );
    same_files(&single, &merged, &FILES);
    let _ = std::fs::remove_dir_all(&root);
}

/// The Monte Carlo's riders are seeded one by one, so three shards merge into one run.
#[test]
fn robustness_shards_merge_into_one_run() {
    let root = tmpdir("robust");
    let dir = |n: &str| root.join(n);
    let one = dir("one");
    let args = |extra: &[&str], out: &Path| {
        let mut a = vec!["control", "robustness", "--samples", "120", "--seed", "7"];
        a.extend_from_slice(extra);
        a.extend(["--out", out.to_str().unwrap()]);
        let (code, _, err) = dicycle(&a);
        assert_eq!(code, 0, "{err}");
    };
    args(&[], &one);
    let shards: Vec<PathBuf> = (0..3)
        .map(|i| {
            let d = dir(&format!("r{i}"));
            args(&["--shard", &format!("{i}/3")], &d);
            d
        })
        .collect();
    let merged = dir("merged");
    let mut a: Vec<&str> = vec!["merge"];
    a.extend(shards.iter().map(|d| d.to_str().unwrap()));
    a.extend(["--out", merged.to_str().unwrap()]);
    let (code, _, err) = dicycle(&a);
    assert_eq!(code, 0, "{err}");
    same_files(&one, &merged, &["robustness.csv", "summary.json"]);
    let _ = std::fs::remove_dir_all(&root);
}

fn lookup<'a>(vars: &'a [(&str, &str)]) -> impl Fn(&str) -> Option<String> + 'a {
    move |k: &str| {
        vars.iter()
            .find(|(n, _)| *n == k)
            .map(|(_, v)| v.to_string())
    }
}

/// I and N from a Slurm array or a Kubernetes Indexed Job; bad values name the variable.
#[test]
fn shards_from_the_schedulers_variables() {
    let slurm = [
        ("SLURM_ARRAY_TASK_ID", "3"),
        ("SLURM_ARRAY_TASK_MIN", "1"),
        ("SLURM_ARRAY_TASK_MAX", "4"),
        ("SLURM_ARRAY_TASK_COUNT", "4"),
    ];
    let s = Shard::from_env(lookup(&slurm)).unwrap();
    assert_eq!((s.index, s.count), (2, 4));
    let k8s = [("JOB_COMPLETION_INDEX", "0"), ("DICYCLE_SHARD_COUNT", "8")];
    let s = Shard::from_env(lookup(&k8s)).unwrap();
    assert_eq!((s.index, s.count), (0, 8));
    let bad: [(&[(&str, &str)], &str); 6] = [
        (&[], "neither SLURM_ARRAY_TASK_ID"),
        (
            &[("SLURM_ARRAY_TASK_ID", "two")],
            "SLURM_ARRAY_TASK_ID = \"two\"",
        ),
        (
            &[("SLURM_ARRAY_TASK_ID", "2")],
            "SLURM_ARRAY_TASK_COUNT is not",
        ),
        (
            &[
                ("SLURM_ARRAY_TASK_ID", "4"),
                ("SLURM_ARRAY_TASK_COUNT", "4"),
            ],
            "SLURM_ARRAY_TASK_ID: shard 4 of 4",
        ),
        (
            &[
                ("SLURM_ARRAY_TASK_ID", "2"),
                ("SLURM_ARRAY_TASK_COUNT", "3"),
                ("SLURM_ARRAY_TASK_STEP", "2"),
            ],
            "SLURM_ARRAY_TASK_STEP = 2",
        ),
        (
            &[("JOB_COMPLETION_INDEX", "1")],
            "DICYCLE_SHARD_COUNT is not",
        ),
    ];
    for (vars, want) in bad {
        let e = Shard::from_env(lookup(vars)).unwrap_err().to_string();
        assert!(e.contains(want), "{vars:?}: {e}");
    }
    for (text, want) in [("3", "expected I/N"), ("4/4", "[0, 3]"), ("0/0", "[1, ")] {
        let e = Shard::parse(text).unwrap_err().to_string();
        assert!(e.contains(want), "{text}: {e}");
    }
    // Through the CLI: exit 2, naming the variable.
    let out = tmpdir("env");
    let o = out.to_str().unwrap();
    let st = study_file("table4.toml");
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_dicycle"))
        .args([
            "sweep",
            st.to_str().unwrap(),
            "--shard-from-env",
            "--out",
            o,
        ])
        .env("SLURM_ARRAY_TASK_ID", "9")
        .env("SLURM_ARRAY_TASK_COUNT", "4")
        .output()
        .unwrap();
    assert_eq!(status.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&status.stderr).contains("SLURM_ARRAY_TASK_ID"));
    let _ = std::fs::remove_dir_all(&out);
}

/// Refinement needs the whole previous round: a sharded refining study is refused.
#[test]
fn a_refining_study_is_refused_with_the_reason() {
    let dir = tmpdir("refine");
    let study = dir.join("refine.toml");
    std::fs::write(
        &study,
        "objective = \"maximize end.x\"\n[scenario]\nmodel = \"linear\"\n[vary]\n\"input.force\" = { from = 60, to = 90, step = 10 }\n[refine]\nrounds = 1\nzoom = 10\n",
    )
    .unwrap();
    let out = dir.join("out");
    let (code, _, err) = dicycle(&[
        "sweep",
        study.to_str().unwrap(),
        "--shard",
        "0/2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("refine rounds"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
