//! Every key of every method's schema is a flag of `incal calibrate`: the keys are read off
//! each method's own settings (serialised, so a key added to a spec is found here without
//! editing this test), the flags off the command line's definition; and the flags added
//! for the keys that once had none give the same plan as the TOML keys.

use clap::{Args, Command};
use harness::{MethodFlags, MethodPlan};

/// The keys of the default settings of method `kind`, as an experiment file writes them.
fn schema_keys(kind: &str) -> Vec<String> {
    let mut t = toml::Table::new();
    t.insert("method".into(), toml::Value::String(kind.into()));
    let plan = MethodPlan::from_table(t, "test").unwrap_or_else(|e| panic!("{kind}: {e}"));
    // JSON keeps the keys whose default is absent (None), which TOML would drop
    let v = serde_json::to_value(&plan.spec).unwrap();
    let keys: Vec<String> = v.as_object().unwrap().keys().cloned().collect();
    assert!(keys.len() > 2, "{kind}: {keys:?}");
    keys
}

#[test]
fn every_key_of_every_method_schema_is_a_flag() {
    let cmd = MethodFlags::augment_args(Command::new("calibrate"));
    let flags: Vec<String> = cmd
        .get_arguments()
        .filter_map(|a| a.get_long().map(String::from))
        .collect();
    let mut checked = 0;
    for kind in calib::MethodKind::ALL {
        for key in schema_keys(kind.name()) {
            let flag = key.replace('_', "-");
            assert!(
                flags.contains(&flag),
                "method `{}`: key `{key}` has no flag --{flag} (flags: {flags:?})",
                kind.name()
            );
            checked += 1;
        }
    }
    assert!(checked >= 40, "only {checked} keys checked");
}

#[test]
fn the_pair_and_switch_flags_give_the_plan_of_their_keys() {
    #[derive(clap::Parser)]
    struct Cli {
        #[command(flatten)]
        flags: MethodFlags,
    }
    let parse = |args: &[&str]| -> MethodPlan {
        let cli = <Cli as clap::Parser>::try_parse_from(args).unwrap();
        MethodPlan::from_flags(&cli.flags).unwrap()
    };
    let toml_plan = |text: &str| -> MethodPlan {
        MethodPlan::from_table(toml::from_str(text).unwrap(), "test").unwrap()
    };
    assert_eq!(
        parse(&[
            "x",
            "--objective",
            "joint",
            "--joint-weights",
            "1,0.25",
            "--initial",
            "9.81,0.5"
        ]),
        toml_plan(
            "method = \"trr\"\nobjective = \"joint\"\njoint_weights = [1.0, 0.25]\ninitial = { kg = 9.81, km = 0.5 }"
        )
    );
    assert_eq!(
        parse(&["x", "--method", "rbf", "--standardise"]),
        toml_plan("method = \"rbf\"\nstandardise = true")
    );
    let bad = <Cli as clap::Parser>::try_parse_from(["x", "--joint-weights", "1"]);
    let msg = bad.err().map(|e| e.to_string()).unwrap_or_default();
    assert!(msg.contains("expected two numbers"), "{msg}");
}
