//! `stewart-run inspect`: the printed Jacobian is the derivative of the printed leg lengths
//! (checked by finite differences of two more `inspect` calls), and the hold voltages balance
//! gravity through the actuator (J^T F = G with F = (K_t/K_a)·I and V = R·I at rest).

mod common;
use common::*;

fn inspect(pose: [f64; 6]) -> serde_json::Value {
    let pose_arg = pose.map(|v| v.to_string()).join(",");
    let output = run(&["inspect", "--json", "--pose", &pose_arg]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    serde_json::from_str(&stdout(&output)).unwrap()
}

fn six(v: &serde_json::Value) -> [f64; 6] {
    std::array::from_fn(|i| v[i].as_f64().unwrap())
}

#[test]
fn jacobian_matches_finite_differences_of_leg_lengths() {
    let pose = [0.01, -0.005, 0.26, 0.02, -0.03, 0.05];
    let at = inspect(pose);
    let h = 1e-6;
    for axis in 0..6 {
        let mut plus = pose;
        plus[axis] += h;
        let mut minus = pose;
        minus[axis] -= h;
        let lp = six(&inspect(plus)["leg_length_m"]);
        let lm = six(&inspect(minus)["leg_length_m"]);
        for leg in 0..6 {
            let numeric = (lp[leg] - lm[leg]) / (2.0 * h);
            let printed = at["jacobian"][leg][axis].as_f64().unwrap();
            assert!(
                (numeric - printed).abs() < 1e-6,
                "J[{leg}][{axis}]: {numeric} vs {printed}"
            );
        }
    }
}

#[test]
fn hold_voltages_balance_gravity() {
    let at = inspect([0.0, 0.0, 0.25, 0.0, 0.0, 0.0]);
    let params = &at["params"];
    let r = params["motor"]["resistance_ohm"].as_f64().unwrap();
    let kt = params["motor"]["torque_constant_nm_per_a"]
        .as_f64()
        .unwrap();
    let lead = params["screw"]["lead_m"].as_f64().unwrap();
    let n = params["drive"]["gear_ratio"].as_f64().unwrap();
    let ka = lead / (2.0 * std::f64::consts::PI * n);
    let v = six(&at["hold_voltage_v"]);
    let force: Vec<f64> = v.iter().map(|v| kt / ka * v / r).collect();
    let gravity = six(&at["gravity"]);
    for axis in 0..6 {
        let jt_f: f64 = (0..6)
            .map(|leg| at["jacobian"][leg][axis].as_f64().unwrap() * force[leg])
            .sum();
        assert!(
            (jt_f - gravity[axis]).abs() < 1e-6 * gravity[2].abs().max(1.0),
            "axis {axis}: {jt_f} vs {}",
            gravity[axis]
        );
    }
    let text = run(&["inspect", "--pose", "0,0,0.25,0,0,0"]);
    assert!(stdout(&text).contains("hold voltages [V]"));
}

#[test]
fn bad_pose_is_rejected() {
    let output = run(&["inspect", "--pose", "0,0,0.25"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(
        stderr(&output).contains("expected 6 comma-separated numbers"),
        "{}",
        stderr(&output)
    );
}
