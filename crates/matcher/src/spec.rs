//! Model names with parameters: `NAME[:k=v,k=v]`, compositions `pre+NAME`, and the two
//! free-form kinds `preds:DIR` and `cmd:COMMAND` whose argument is taken verbatim (their
//! parameters go in brackets: `cmd[timeout=30,ext=npy]:python run.py {left} {right} {out}`).

use std::collections::BTreeMap;

/// A parsed model name: `[pre+…]NAME[:arg][:k=v,…]`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ModelSpec {
    /// Pre-processing stages applied to both views first (`dcp` in `dcp+sgm`).
    pub stages: Vec<String>,
    /// The model's kind, the last stage of the composition (`sgm`, `cfdnet`, `cmd`).
    pub name: String,
    /// The `k=v` parameters, by key, values as written.
    pub params: BTreeMap<String, String>,
    /// The verbatim argument of `preds:` / `cmd:` (and of `cfdnet:WEIGHTS`, `raft-stereo:PATH`):
    /// the text after the colon up to the first `,key=value`.
    pub arg: Option<String>,
}

/// A model name that does not parse.
#[derive(Debug, thiserror::Error, PartialEq)]
#[error("bad model name {spec:?}: {reason}")]
pub struct SpecError {
    pub(crate) spec: String,
    pub(crate) reason: String,
}

/// Kinds whose argument is a free-form string (a path or a command) rather than `k=v` pairs.
const VERBATIM: [&str; 2] = ["preds", "cmd"];

/// A pre-processing stage of a composition (`dcp+MODEL`, `ffa:W+MODEL`, `aod:W+MODEL`): every
/// stage the parser knows, each fact a method with one match, so a new stage is one variant.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StageKind {
    /// Dark-channel-prior dehazing: `dcp+MODEL`, no argument.
    Dcp,
    /// FFA-Net dehazing: `ffa:W+MODEL`.
    Ffa,
    /// AOD-Net dehazing: `aod:W+MODEL`.
    Aod,
}

impl StageKind {
    /// Every stage.
    pub const ALL: [StageKind; 3] = [StageKind::Dcp, StageKind::Ffa, StageKind::Aod];

    /// Its name in a spec.
    pub fn name(self) -> &'static str {
        match self {
            StageKind::Dcp => "dcp",
            StageKind::Ffa => "ffa",
            StageKind::Aod => "aod",
        }
    }

    /// Whether its argument is a weight file, up to the `+` (so a weight path may not
    /// contain `+`); `dcp` takes none.
    pub fn takes_weights(self) -> bool {
        match self {
            StageKind::Dcp => false,
            StageKind::Ffa | StageKind::Aod => true,
        }
    }

    /// The stage called `name`.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }
}

impl ModelSpec {
    /// Parses a model name such as `sgm:paths=8` or `dcp+sgm`.
    pub fn parse(s: &str) -> Result<Self, SpecError> {
        let err = |reason: &str| SpecError {
            spec: s.to_string(),
            reason: reason.to_string(),
        };
        let mut rest = s.trim();
        let mut peeled = vec![];
        loop {
            if let Some((k, r)) = StageKind::ALL
                .iter()
                .filter(|k| !k.takes_weights())
                .find_map(|k| Some((k, rest.strip_prefix(k.name())?.strip_prefix('+')?)))
            {
                peeled.push(k.name().to_string());
                rest = r.trim_start();
                continue;
            }
            let Some(k) = StageKind::ALL
                .iter()
                .filter(|k| k.takes_weights())
                .map(|k| k.name())
                .find(|k| rest.strip_prefix(*k).is_some_and(|r| r.starts_with(':')))
            else {
                break;
            };
            let i = rest.find('+').ok_or_else(|| {
                err(&format!(
                    "{k}:WEIGHTS dehazes for a stereo model: {k}:WEIGHTS+MODEL"
                ))
            })?;
            if rest[k.len() + 1..i].trim().is_empty() {
                return Err(err(&format!("{k}: needs the dehazer's weights")));
            }
            peeled.push(rest[..i].trim().to_string());
            rest = rest[i + 1..].trim_start();
        }
        let mut spec = Self::parse_body(s, rest)?;
        peeled.append(&mut spec.stages);
        spec.stages = peeled;
        Ok(spec)
    }

    /// One stage of a composition on its own (`ffa:w.cfd,device=cpu` → name `ffa`, arg, params).
    pub fn parse_stage(stage: &str) -> Result<Self, SpecError> {
        Self::parse_body(stage, stage.trim())
    }

    /// A spec after its learned stages (`s` is the whole text, for errors).
    fn parse_body(s: &str, s_trim: &str) -> Result<Self, SpecError> {
        let err = |reason: &str| SpecError {
            spec: s.to_string(),
            reason: reason.to_string(),
        };
        if s_trim.is_empty() {
            return Err(err("empty"));
        }
        // `cmd:` takes everything after it, '+' and ',' included.
        for kind in VERBATIM {
            let Some(rest) = s_trim.strip_prefix(kind) else {
                continue;
            };
            let (params, rest) = match rest.strip_prefix('[') {
                Some(r) => {
                    let (inner, after) = r.split_once(']').ok_or_else(|| err("unclosed '['"))?;
                    (Some(inner), after)
                }
                None => (None, rest),
            };
            let Some(rest) = rest.strip_prefix(':') else {
                continue;
            };
            if rest.trim().is_empty() {
                return Err(err(&format!("{kind}: needs an argument")));
            }
            let mut map: BTreeMap<String, String> = BTreeMap::new();
            let mut last: Option<String> = None;
            for item in params
                .unwrap_or("")
                .split(',')
                .map(str::trim)
                .filter(|i| !i.is_empty())
            {
                match (item.split_once('='), &last) {
                    (Some((k, v)), _) => {
                        map.insert(k.trim().to_string(), v.trim().to_string());
                        last = Some(k.trim().to_string());
                    }
                    // A list value goes on past commas: `files=a.py,b.pt`.
                    (None, Some(k)) => {
                        let v = map.get_mut(k).expect("the key was just inserted");
                        v.push(',');
                        v.push_str(item);
                    }
                    (None, None) => return Err(err(&format!("{item:?} is not key=value"))),
                }
            }
            return Ok(ModelSpec {
                stages: vec![],
                name: kind.to_string(),
                params: map,
                arg: Some(rest.trim().to_string()),
            });
        }
        let (head, tail) = match s_trim.split_once(':') {
            Some((h, t)) => (h, Some(t)),
            None => (s_trim, None),
        };
        let mut parts: Vec<String> = head.split('+').map(|p| p.trim().to_string()).collect();
        if parts.iter().any(std::string::String::is_empty) {
            return Err(err("empty stage in a '+' composition"));
        }
        let name = parts.pop().expect("split yields at least one part");
        let mut params = BTreeMap::new();
        let mut arg = None;
        if let Some(t) = tail {
            for (i, item) in t.split(',').enumerate() {
                let item = item.trim();
                if item.is_empty() {
                    continue;
                }
                match item.split_once('=') {
                    Some((k, v)) if !k.trim().is_empty() => {
                        if params
                            .insert(k.trim().to_string(), v.trim().to_string())
                            .is_some()
                        {
                            return Err(err(&format!("parameter {k:?} given twice")));
                        }
                    }
                    _ if i == 0 => arg = Some(item.to_string()),
                    _ => return Err(err(&format!("{item:?} is not key=value"))),
                }
            }
        }
        Ok(ModelSpec {
            stages: parts,
            name,
            params,
            arg,
        })
    }

    /// Canonical text: stages, name, sorted parameters (used for cache keys and table rows).
    pub fn canonical(&self) -> String {
        if VERBATIM.contains(&self.name.as_str()) {
            let params: Vec<String> = self
                .params
                .iter()
                .map(|(k, v)| format!("{k}={v}"))
                .collect();
            let bracket = if params.is_empty() {
                String::new()
            } else {
                format!("[{}]", params.join(","))
            };
            let stages: String = self.stages.iter().map(|st| format!("{st}+")).collect();
            return format!(
                "{stages}{}{bracket}:{}",
                self.name,
                self.arg.as_deref().unwrap_or("")
            );
        }
        let mut s = String::new();
        for st in &self.stages {
            s.push_str(st);
            s.push('+');
        }
        s.push_str(&self.name);
        let mut items: Vec<String> = Vec::new();
        if let Some(a) = &self.arg {
            items.push(a.clone());
        }
        items.extend(self.params.iter().map(|(k, v)| format!("{k}={v}")));
        if !items.is_empty() {
            s.push(':');
            s.push_str(&items.join(","));
        }
        s
    }

    /// Parameter `key` parsed as `T`, or `default`; a bad value is an error naming the key.
    pub fn get<T: std::str::FromStr>(&self, key: &str, default: T) -> Result<T, SpecError> {
        match self.params.get(key) {
            None => Ok(default),
            Some(v) => v.parse().map_err(|_| SpecError {
                spec: self.canonical(),
                reason: format!("{key}={v} is not a valid value"),
            }),
        }
    }

    /// Fails on any parameter not in `known` (a typo must not be silently ignored).
    pub fn check_keys(&self, known: &[&str]) -> Result<(), SpecError> {
        for k in self.params.keys() {
            if !known.contains(&k.as_str()) {
                return Err(SpecError {
                    spec: self.canonical(),
                    reason: format!("unknown parameter {k:?} (known: {})", known.join(", ")),
                });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_names_params_and_compositions() {
        let s = ModelSpec::parse("sgm:paths=8,p1=8,p2=32").unwrap();
        assert_eq!((s.name.as_str(), s.params["p2"].as_str()), ("sgm", "32"));
        assert_eq!(s.canonical(), "sgm:p1=8,p2=32,paths=8");
        let s = ModelSpec::parse("dcp+sgm").unwrap();
        assert_eq!(s.stages, vec!["dcp"]);
        assert_eq!(s.name, "sgm");
        let s = ModelSpec::parse("cfdnet:weights/tiny.bpk,iters=8").unwrap();
        assert_eq!(s.arg.as_deref(), Some("weights/tiny.bpk"));
        assert_eq!(s.get("iters", 12usize).unwrap(), 8);
        assert!(s.get::<usize>("iters", 1).is_ok());
        let s = ModelSpec::parse("cmd:python run.py {left} {right} {out}, x+y").unwrap();
        assert_eq!(
            s.arg.as_deref(),
            Some("python run.py {left} {right} {out}, x+y")
        );
        assert!(ModelSpec::parse("").is_err());
        assert!(ModelSpec::parse("+sgm").is_err());
        assert!(ModelSpec::parse("sgm:p1=1,p1=2").is_err());
        assert!(ModelSpec::parse("sgm:p1=1,oops").is_err());
        assert!(ModelSpec::parse("preds:").is_err());
        let s = ModelSpec::parse("cmd[timeout=5]:sleep 10").unwrap();
        assert_eq!(
            (s.params["timeout"].as_str(), s.arg.as_deref()),
            ("5", Some("sleep 10"))
        );
        assert_eq!(s.canonical(), "cmd[timeout=5]:sleep 10");
        // Learned dehazers take a weight path up to the '+', parameters included.
        let s = ModelSpec::parse("ffa:w/ffa.cfd,device=cpu+dcp+cfdnet:w/s.cfd,iters=4").unwrap();
        assert_eq!(s.stages, vec!["ffa:w/ffa.cfd,device=cpu", "dcp"]);
        assert_eq!(
            (s.name.as_str(), s.arg.as_deref()),
            ("cfdnet", Some("w/s.cfd"))
        );
        assert_eq!(
            s.canonical(),
            "ffa:w/ffa.cfd,device=cpu+dcp+cfdnet:w/s.cfd,iters=4"
        );
        let s = ModelSpec::parse("aod:a.cfd+preds:out/x+y").unwrap();
        assert_eq!(
            (s.stages[0].as_str(), s.arg.as_deref()),
            ("aod:a.cfd", Some("out/x+y"))
        );
        assert_eq!(s.canonical(), "aod:a.cfd+preds:out/x+y");
        assert!(
            ModelSpec::parse("ffa:w.cfd")
                .unwrap_err()
                .reason
                .contains("ffa:WEIGHTS+MODEL")
        );
        assert!(ModelSpec::parse("aod:+sgm").is_err());
        let s = ModelSpec::parse("sgm:p9=1").unwrap();
        assert!(s.check_keys(&["p1"]).unwrap_err().reason.contains("p9"));
        assert!(
            ModelSpec::parse("sgm:p1=x")
                .unwrap()
                .get("p1", 1u32)
                .is_err()
        );
    }
}
