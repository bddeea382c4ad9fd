//! Tests of [`super`].

use super::*;
use faer::Col;

fn parse(text: &str) -> Result<TrajectoryFile, DataError> {
    TrajectoryFile::parse("d.csv", text, &Columns::default())
}

fn err(text: &str) -> String {
    parse(text).unwrap_err().to_string()
}

const GOOD: &str = "traj,t,x0,x1,u0,split,note\n\
    a,0,1.5,-2,0.25,test,hi\n\
    a,1,1.25e-3,3,,test,\"x,y\"\n\
    b,0,0,0,1,,\n\
    b,1,0.1,0.2,-1,,\n\
    b,2,0.30000000000000004,5e300,nan,,\n";

#[test]
fn a_long_or_multi_line_cell_gives_a_short_one_line_message() {
    let long = "9".repeat(500) + "x";
    let e = err(&format!("traj,t,x0,u0\n0,0,{long},1\n0,1,1,\n"));
    assert!(e.starts_with("d.csv:2: x0 = \"999"), "{e}");
    assert!(e.contains("…\" is not a number") && e.len() < 120, "{e}");
    // A quoted traj id holding line breaks, then a gap in its t.
    let e = err("traj,t,x0,u0\n\"a\nb\",0,1,1\n\"a\nb\",2,1,\n");
    assert!(
        !e.contains('\n') && e.contains("traj a\\nb: t = 2 follows t = 0"),
        "{e}"
    );
}

#[test]
fn reads_states_controls_splits_and_extras() {
    let f = parse(GOOD).unwrap();
    assert_eq!(f.state_columns, ["x0", "x1"]);
    assert_eq!(f.control_columns, ["u0"]);
    assert_eq!(f.extra_columns, ["note"]);
    assert_eq!(f.trajectories.len(), 2);
    let a = &f.trajectories[0];
    assert_eq!((a.id.as_str(), a.split, a.line), ("a", Split::Test, 2));
    assert_eq!(a.trajectory.len(), 1);
    assert_eq!(a.extras[1], ["x,y"]);
    let b = &f.trajectories[1].trajectory;
    assert_eq!(f.trajectories[1].split, Split::Train);
    assert_eq!(b.len(), 2);
    assert_eq!(b.states[2][0], 0.30000000000000004);
    assert_eq!(b.controls[1][0], -1.0);
}

#[test]
fn csv_round_trips_bit_for_bit() {
    let f = parse(GOOD).unwrap();
    let text = f.to_csv();
    let g = parse(&text).unwrap();
    assert_eq!(f, g);
    // Our own output is a fixed point.
    assert_eq!(g.to_csv(), text);
}

#[test]
fn named_columns_map_other_headers() {
    let text = "t,traj,pos,vel,force\n0,1,1,2,3\n1,1,4,5,\n";
    let cols = Columns::from_lists(Some("pos,vel"), Some("force"));
    let f = TrajectoryFile::parse("d.csv", text, &cols).unwrap();
    assert_eq!(f.trajectories[0].trajectory.states[1][1], 5.0);
    assert_eq!(f.trajectories[0].trajectory.controls[0][0], 3.0);
}

#[test]
fn every_bad_case_names_its_line() {
    let cases: [(&str, &str); 14] = [
        ("t,x0,u0\n0,1,1\n", "d.csv:1: missing column `traj`"),
        ("traj,x0,u0\n0,1,1\n", "d.csv:1: missing column `t`"),
        (
            "traj,t,x0,x2,u0\n0,0,1,1,1\n",
            "d.csv:1: missing column `x1`",
        ),
        ("traj,t,u0\n0,0,1\n", "d.csv:1: no state columns"),
        (
            "traj,t,x0,u0\n0,0,1,1\n0,1,inf,\n",
            "d.csv:3: x0 = \"inf\" is not finite",
        ),
        (
            "traj,t,x0,u0\n0,0,nan,1\n0,1,1,\n",
            "d.csv:2: x0 = \"nan\" is not finite",
        ),
        (
            "traj,t,x0,u0\n0,0,1,abc\n0,1,1,\n",
            "d.csv:2: u0 = \"abc\" is not a number",
        ),
        (
            "traj,t,x0,u0\n0,0,1,1\n0,2,1,\n",
            "d.csv:3: traj 0: t = 2 follows t = 0 (a gap",
        ),
        (
            "traj,t,x0,u0\n0,0,1,1\n0,0,1,\n",
            "d.csv:3: traj 0: duplicate t = 0",
        ),
        (
            "traj,t,x0,u0\n0,1,1,1\n0,2,1,\n",
            "d.csv:2: traj 0 starts at t = 1",
        ),
        (
            "traj,t,x0,u0\n0,0,1,1\n0,1,1,\n7,0,1,\n",
            "d.csv:4: traj 7 has 1 row",
        ),
        (
            "traj,t,x0,u0\n0,0,1,\n0,1,1,\n",
            "d.csv:2: traj 0: controls are empty or nan",
        ),
        (
            "traj,t,x0,u0,split\n0,0,1,1,train\n0,1,1,,test\n",
            "d.csv:3: traj 0: split test differs",
        ),
        (
            "traj,t,x0,u0\n0,0,1,1\n0,1,1\n",
            "d.csv:3: has 3 fields, the header has 4",
        ),
    ];
    for (text, want) in cases {
        let got = err(text);
        assert!(
            got.starts_with(want),
            "{text:?}: got {got:?}, want {want:?}"
        );
        assert_eq!(got.lines().count(), 1);
    }
    assert!(err("traj,t,x0,u0\n").starts_with("d.csv:2: no data rows"));
    assert!(err("traj,t,x0,u0,split\n0,0,1,1,dev\n0,1,1,,\n").contains("split = \"dev\""));
    assert!(err("traj,t,x0,u0\n0,-1,1,1\n").contains("not a non-negative integer"));
}

#[test]
fn uncontrolled_trajectories_have_empty_controls() {
    let f = parse("traj,t,x0\n0,0,1\n0,1,2\n").unwrap();
    let tr = &f.trajectories[0].trajectory;
    assert_eq!(tr.len(), 1);
    assert_eq!((tr.controls.len(), tr.controls[0].len()), (1, 0));
}

#[test]
fn run_file_has_trial_method_iteration_columns() {
    let tr = Trajectory {
        states: vec![Col::zeros(2), Col::from_fn(2, |i| i as f64)].into(),
        controls: vec![Col::from_fn(1, |_| 0.5)].into(),
    };
    let f = from_run(2, 1, &[(3, "dagger".into(), 2, tr)]);
    let text = f.to_csv();
    assert!(
        text.starts_with(
            "traj,t,x0,x1,u0,split,trial,method,iteration\n0,0,0,0,0.5,train,3,dagger,2\n"
        ),
        "{text}"
    );
    let g = parse(&text).unwrap();
    assert_eq!(g.to_csv(), text);
}
