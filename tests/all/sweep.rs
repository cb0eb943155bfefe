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

/// A sweep file's text with `head` after its common keys (no `hold`) and then `axes`.
fn spec(head: &str, axes: &str) -> String {
    format!(
        "format = \"caudal-sweep/1\"\nname = \"t\"\ndesign = \"builtin:mcmastercarp\"\nmode = \"planar\"\nduration_s = 3.0\ndt_s = 0.004\n{head}{axes}"
    )
}

const FREQ_AMP: &str = "[[axis]]\nkey = \"tail.freq_hz\"\nvalues = [0.6, 1.0, 1.4]\n[[axis]]\nkey = \"tail.amp_deg\"\nvalues = [15.0, 25.0]\n";

/// Any one or two numeric axes: `hold` only with an aspect-ratio axis, where it is required;
/// the plots are over the sweep's own axes (a heatmap over two, a line over one).
#[test]
fn any_numeric_axes_and_hold_only_with_the_aspect_ratio() {
    let parse = |text: &str| Sweep::parse(text, Path::new("s.toml"));
    let two = parse(&spec("", FREQ_AMP)).unwrap();
    assert_eq!(two.len(), 6);
    assert_eq!(two.spec.hold, None);
    let one = parse(&spec(
        "",
        "[[axis]]\nkey = \"tail.freq_hz\"\nvalues = [0.6, 1.2]\n",
    ))
    .unwrap();
    let e = parse(&spec("hold = \"span\"\n", FREQ_AMP))
        .unwrap_err()
        .to_string();
    assert!(e.contains("key `hold`") && e.contains("remove it"), "{e}");
    let e = parse(&spec(
        "",
        "[[axis]]\nkey = \"caudal_fin.aspect_ratio\"\nvalues = [4.0]\n",
    ))
    .unwrap_err()
    .to_string();
    assert!(e.contains("key `hold`") && e.contains("span"), "{e}");
    let e = parse(&spec("", "")).unwrap_err().to_string();
    assert!(e.contains("at least one axis"), "{e}");
    let dir = tempfile::tempdir().unwrap();
    for (sw, name, want) in [
        (&two, "two", ["heatmap_speed.png", "heatmap_efficiency.png"]),
        (&one, "one", ["line_speed.png", "line_efficiency.png"]),
    ] {
        let rows = run_cpu(sw, &(0..sw.len()).collect::<Vec<_>>(), &|_| {}).unwrap();
        let out = dir.path().join(name);
        write_results(&out, sw, &rows, 0.0, "cpu", None, None).unwrap();
        for f in want {
            let png = std::fs::read(out.join(f)).unwrap();
            assert_eq!(&png[1..4], b"PNG", "{name}: {f}");
        }
        // Speed rises with the tail-beat frequency, the first axis of both.
        let speed = |f: f64| {
            rows.iter()
                .filter(|r| r.point[0] == f)
                .filter_map(|r| r.get(caudal::sweep::Column::SteadySurgeSpeed))
                .fold(0.0, f64::max)
        };
        assert!(speed(1.2_f64.min(sw.axes[0].1[1])) > speed(0.6), "{name}");
    }
}

#[test]
fn sweep_file_errors() {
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
