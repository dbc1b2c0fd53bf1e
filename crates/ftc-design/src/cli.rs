//! Command-line helpers of the examples: `--key value` options and the `--set key=json`
//! overrides of the controller parameters.

use ftc::params::Params;

/// The argument after the first `key` in `args`, if any (`--dur 180` → `Some("180")`).
pub fn option(args: &[String], key: &str) -> Option<String> {
    args.iter().position(|a| a == key).and_then(|i| args.get(i + 1)).cloned()
}

/// `p` with every `--set key=json_value` of `args` applied in order (repeatable; a later one
/// wins): `key` a field of [`Params`], the value in JSON (`--set sta_k1=[1.5,2.0]`,
/// `--set algorithm="PI"`). Errors name the override: no `=`, an unknown field, a value that is
/// not JSON or not of the field's type. The result is not validated (the controller does that).
pub fn with_overrides(mut p: Params, args: &[String]) -> Result<Params, String> {
    for (i, a) in args.iter().enumerate() {
        if a != "--set" {
            continue;
        }
        let kv = args.get(i + 1).ok_or("--set needs key=json_value")?;
        let (k, v) = kv.split_once('=').ok_or_else(|| format!("--set {kv}: expected key=json_value"))?;
        let mut j = serde_json::to_value(&p).map_err(|e| e.to_string())?;
        let slot = j.get_mut(k).ok_or_else(|| format!("--set {kv}: no parameter {k}"))?;
        *slot = serde_json::from_str(v).map_err(|e| format!("--set {kv}: {v} is not JSON: {e}"))?;
        p = serde_json::from_value(j).map_err(|e| format!("--set {kv}: {e}"))?;
    }
    Ok(p)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(a: &[&str]) -> Vec<String> {
        a.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn options_and_overrides() {
        let a = args(&["prog", "--dur", "12", "--set", "tau_f=0.5", "--set", "sta_k1=[1.0,2.0]", "--set", "tau_f=0.7"]);
        assert_eq!(option(&a, "--dur").as_deref(), Some("12"));
        assert_eq!(option(&a, "--csv"), None);
        let p = with_overrides(Params::default(), &a).unwrap();
        assert_eq!(p.tau_f, 0.7);
        assert_eq!(p.sta_k1, [1.0, 2.0]);
        assert_eq!(Params { tau_f: 0.7, sta_k1: [1.0, 2.0], ..Params::default() }, p);
    }

    #[test]
    fn bad_overrides_are_errors() {
        for (a, want) in [
            (&["--set", "tau_f"][..], "key=json_value"),
            (&["--set"][..], "key=json_value"),
            (&["--set", "tau_ff=0.5"][..], "no parameter tau_ff"),
            (&["--set", "tau_f=zero"][..], "not JSON"),
            (&["--set", "tau_f=[1,2]"][..], "tau_f=[1,2]"),
        ] {
            let e = with_overrides(Params::default(), &args(a)).unwrap_err();
            assert!(e.contains(want), "{a:?}: {e}");
        }
    }
}
