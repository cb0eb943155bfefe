//! Sweeps: grid expansion, the hold, shards merging into exactly the unsharded results, and
//! the sweep file's errors.

use caudal::report::sweep::{merge, write_results};
use caudal::sweep::{Sweep, run_cpu};
use std::path::Path;

fn small() -> Sweep {
    Sweep::load(Some(Path::new("tests/fixtures/small-sweep.toml"))).unwrap()
}

#[test]
fn grid_and_hold() {
    let s = small();
    assert_eq!(s.len(), 12);
    assert_eq!(s.point(0), vec![4.0, 0.0, 0.0]);
    assert_eq!(s.point(1), vec![4.0, 0.0, 8.0]);
    assert_eq!(s.point(11), vec![7.2, 40.0, 8.0]);
    // hold = "area": the fin area stays the prototype's while the span follows the AR.
    let base = caudal::design::Design::mcmastercarp()
        .caudal_planform()
        .area_m2;
    for i in [0, 7, 11] {
        let p = s.design_of(i).unwrap().caudal_planform();
        assert!((p.area_m2 - base).abs() < 1e-15);
        assert!((p.span_m * p.span_m / p.area_m2 - s.point(i)[0]).abs() < 1e-12);
    }
}

#[test]
fn shards_merge_into_the_unsharded_results() {
    let s = small();
    let dir = tempfile::tempdir().unwrap();
    let all: Vec<usize> = (0..s.len()).collect();
    let rows = run_cpu(&s, &all, &|_| {}).unwrap();
    assert!(rows.iter().all(|r| r.failure.is_none()));
    // Biased instances have a turning radius, straight ones none.
    assert!(
        rows.iter()
            .all(|r| r.get(caudal::sweep::Column::TurningRadius).is_some() == (r.point[2] != 0.0))
    );
    let whole = dir.path().join("whole");
    write_results(&whole, &s, &rows, 1.0, "cpu", None, None).unwrap();
    let mut shards = Vec::new();
    for i in 0..3 {
        let which = s.shard(i, 3);
        let part = run_cpu(&s, &which, &|_| {}).unwrap();
        let d = dir.path().join(format!("shard{i}"));
        write_results(&d, &s, &part, 0.5, "cpu", None, Some((i, 3))).unwrap();
        shards.push(d);
    }
    let merged = dir.path().join("merged");
    merge(
        &[shards[2].clone(), shards[0].clone(), shards[1].clone()],
        &merged,
    )
    .unwrap();
    for f in ["results.csv", "heatmap_speed.png", "heatmap_efficiency.png"] {
        assert_eq!(
            std::fs::read(whole.join(f)).unwrap(),
            std::fs::read(merged.join(f)).unwrap(),
            "{f} differs"
        );
    }
    let strip = |p: &Path| {
        let mut v: serde_json::Value =
            serde_json::from_slice(&std::fs::read(p.join("summary.json")).unwrap()).unwrap();
        let o = v.as_object_mut().unwrap();
        o.remove("wall_s");
        o.remove("instance_steps_per_s");
        v
    };
    assert_eq!(strip(&whole), strip(&merged));
    // A missing shard is refused, and nothing is written.
    let e = merge(&shards[..2], &dir.path().join("x"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("expected shards 0..3"), "{e}");
    assert!(!dir.path().join("x").exists());
}

fn err(text: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("s.toml");
    let full = format!(
        "format = \"caudal-sweep/1\"\nname = \"t\"\ndesign = \"builtin:mcmastercarp\"\nmode = \"planar\"\nduration_s = 5.0\ndt_s = 0.004\nhold = \"span\"\n{text}"
    );
    std::fs::write(&p, full).unwrap();
    Sweep::load(Some(&p)).unwrap_err().to_string()
}

const AXES: &str = "[[axis]]\nkey = \"caudal_fin.aspect_ratio\"\nvalues = [5.0]\n[[axis]]\nkey = \"caudal_fin.sweep_le_deg\"\nvalues = [10.0]\n";

#[test]
fn sweep_file_errors() {
    let e = err("[[axis]]\nkey = \"caudal_fin.aspect_ratio\"\nvalues = [5.0]\n");
    assert!(
        e.contains("s.toml") && e.contains("caudal_fin.sweep_le_deg"),
        "{e}"
    );
    let e = err(&format!(
        "{AXES}[[axis]]\nkey = \"tail.colour\"\nvalues = [1.0]\n"
    ));
    assert!(
        e.contains("`tail.colour` is not a numeric design key"),
        "{e}"
    );
    // A near miss is named.
    let e = err(&format!(
        "{AXES}[[axis]]\nkey = \"tail.freq_hzz\"\nvalues = [1.0]\n"
    ));
    assert!(e.contains("did you mean `tail.freq_hz`?"), "{e}");
    let e = err(&format!(
        "{AXES}[[axis]]\nkey = \"tail.freq_hz\"\nvalues = [1.0]\nfrom = 1.0\n"
    ));
    assert!(e.contains("give either `values`"), "{e}");
    let e = err(&AXES.replace("values = [5.0]", "values = [50.0]"));
    assert!(
        e.contains("instance 0")
            && e.contains("caudal_fin.aspect_ratio = 50")
            && e.contains("[0.5, 30]"),
        "{e}"
    );
    let e = err(&format!("{AXES}extra = 1\n"));
    assert!(e.contains("unknown field"), "{e}");
    let e = err(&AXES.replace(
        "[[axis]]\nkey = \"caudal_fin.sweep_le_deg\"",
        "[[axis]]\nkey = \"caudal_fin.aspect_ratio\"",
    ));
    assert!(e.contains("swept twice"), "{e}");
    let full = AXES.to_string();
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("m.toml");
    std::fs::write(&p, format!("format = \"caudal-sweep/1\"\nname = \"t\"\ndesign = \"builtin:mcmastercarp\"\nmode = \"3d\"\nduration_s = 5.0\ndt_s = 0.004\nhold = \"span\"\n{full}")).unwrap();
    let e = Sweep::load(Some(&p)).unwrap_err().to_string();
    assert!(
        e.contains("m.toml") && e.contains("line 4") && e.contains("expected `6dof` or `planar`"),
        "{e}"
    );
}

#[test]
fn the_default_sweep_is_valid() {
    let s = Sweep::load(None).unwrap();
    assert!(s.len() >= 100);
}
