//! Parameter sets, loading and validation (no solving).

use mpc::{MpcError, Params};

#[test]
fn built_in_sets_are_valid_and_match_notes() {
    let e = Params::example1();
    e.validate().unwrap();
    assert_eq!((e.l, e.m_bar, e.delta, e.horizon), (0.25, 15, 0.2, 20));
    assert_eq!((e.vx_des, e.x_m, e.v_max, e.a_max), (0.2, 0.2, [0.2; 2], [0.2; 2]));
    assert_eq!((e.scenario.start.x, e.scenario.start.z), (0.7, 0.0));
    let x = Params::experiment();
    x.validate().unwrap();
    assert_eq!((x.m_bar, x.delta, x.prediction_period(), x.horizon), (10, 0.3, 1.2, 10));
    assert_eq!((x.vx_des, x.x_m, x.v_max, x.a_max), (0.04, 0.05, [0.05; 2], [0.25; 2]));
    assert_eq!(x.scenario.step_x - x.scenario.start.x, 0.8);
}

#[test]
fn json_and_toml_round_trip() {
    for p in [Params::example1(), Params::experiment()] {
        let j = serde_json::to_string(&p).unwrap();
        assert_eq!(Params::from_json_str(&j).unwrap(), p);
        let t = p.to_toml_string().unwrap();
        assert_eq!(Params::from_toml_str(&t).unwrap(), p);
    }
}

#[test]
fn files_by_extension() {
    let dir = std::env::temp_dir().join(format!("mpc_params_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = Params::experiment();
    std::fs::write(dir.join("p.toml"), p.to_toml_string().unwrap()).unwrap();
    std::fs::write(dir.join("p.json"), serde_json::to_string(&p).unwrap()).unwrap();
    assert_eq!(Params::from_file(&dir.join("p.toml")).unwrap(), p);
    assert_eq!(Params::from_file(&dir.join("p.json")).unwrap(), p);
    assert!(matches!(Params::from_file(&dir.join("p.yaml")), Err(MpcError::Io { .. })));
    assert!(matches!(Params::from_file(&dir.join("missing.toml")), Err(MpcError::Io { .. })));
    std::fs::remove_dir_all(&dir).ok();
}

fn rejects(f: impl FnOnce(&mut Params), field: &str) {
    let mut p = Params::example1();
    f(&mut p);
    match p.validate() {
        Err(MpcError::InvalidParam { name, .. }) => assert_eq!(name, field),
        other => panic!("expected InvalidParam for {field}, got {other:?}"),
    }
    // The loaders validate too.
    let j = serde_json::to_string(&p).unwrap();
    assert!(Params::from_json_str(&j).is_err(), "{field}: JSON loader accepted it");
}

#[test]
fn validation_names_the_bad_field() {
    rejects(|p| p.scenario.step_h = 0.25, "scenario.step_h"); // Assumption 1: h < l
    rejects(|p| p.scenario.estimate.z_s = 0.3, "estimate.z_s");
    rejects(|p| p.horizon = 0, "horizon");
    rejects(|p| p.delta = 0.0, "delta");
    rejects(|p| p.delta_c = Some(0.1), "delta_c"); // δ_c < δ
    rejects(|p| p.v_max[1] = -0.2, "v_max[1]");
    rejects(|p| p.a_max[0] = 0.0, "a_max[0]");
    rejects(|p| p.l = f64::NAN, "l");
    rejects(|p| p.q[2] = -1.0, "q[2]");
    rejects(|p| p.scenario.estimate.x_err = -0.01, "estimate.x_err");
    rejects(|p| p.gains[1] = 0.0, "gains[1]");
}

#[test]
fn bad_text_is_an_error_not_a_panic() {
    assert!(matches!(Params::from_json_str("{"), Err(MpcError::Parse { format: "JSON", .. })));
    assert!(matches!(Params::from_toml_str("l = "), Err(MpcError::Parse { format: "TOML", .. })));
    // Unknown fields are refused (typos would otherwise be ignored).
    let mut v: serde_json::Value = serde_json::to_value(Params::example1()).unwrap();
    v["horizn"] = serde_json::json!(3);
    assert!(matches!(Params::from_json_str(&v.to_string()), Err(MpcError::Parse { .. })));
    // Optional fields take their defaults.
    let mut v: serde_json::Value = serde_json::to_value(Params::example1()).unwrap();
    let o = v.as_object_mut().unwrap();
    o.remove("delta_c");
    o.remove("transition");
    o.remove("gains");
    o.remove("r_kappa2");
    assert_eq!(Params::from_json_str(&v.to_string()).unwrap(), Params::example1());
}
