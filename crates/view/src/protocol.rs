//! The page's messages: one JSON object per WebSocket text message, `{"op": ...}`. Anything
//! else is answered with a `{"type": "bad_request"}` message naming what was wrong; the
//! connection stays open.

use crate::live::Command;
use illum_render::IntegratorKind;
use illum_shading::ReflectionModel;
use serde_json::Value;

fn number(v: &Value, key: &str) -> Result<f32, String> {
    let x = v
        .get(key)
        .and_then(Value::as_f64)
        .ok_or_else(|| format!("`{key}` must be a number"))?;
    let x = x as f32;
    if !x.is_finite() {
        return Err(format!("`{key}` must be a finite number of f32 range"));
    }
    Ok(x)
}

fn text<'a>(v: &'a Value, key: &str) -> Result<&'a str, String> {
    v.get(key)
        .and_then(Value::as_str)
        .ok_or_else(|| format!("`{key}` must be a string"))
}

/// Parses one message.
pub fn parse(message: &str) -> Result<Command, String> {
    let v: Value = serde_json::from_str(message).map_err(|e| format!("not JSON: {e}"))?;
    if !v.is_object() {
        return Err("a message is a JSON object with an `op`".into());
    }
    let op = text(&v, "op")?;
    Ok(match op {
        "orbit" => Command::Orbit {
            dx: number(&v, "dx")?,
            dy: number(&v, "dy")?,
        },
        "pan" => Command::Pan {
            dx: number(&v, "dx")?,
            dy: number(&v, "dy")?,
        },
        "zoom" => Command::Zoom {
            steps: number(&v, "steps")?,
        },
        "integrator" => Command::Integrator(match text(&v, "value")? {
            "local" => IntegratorKind::Local,
            "whitted" => IntegratorKind::Whitted,
            "path" => IntegratorKind::Path,
            other => {
                return Err(format!(
                    "integrator {other:?}: expected local, whitted or path"
                ));
            }
        }),
        "model" => Command::Model(match text(&v, "value")? {
            "phong" => ReflectionModel::Phong,
            "blinn" => ReflectionModel::Blinn,
            other => return Err(format!("model {other:?}: expected phong or blinn")),
        }),
        "effect" => Command::Effect {
            name: text(&v, "name")?.to_string(),
            on: v
                .get("on")
                .and_then(Value::as_bool)
                .ok_or("`on` must be true or false")?,
        },
        "reset" => Command::Reset,
        "save" => Command::Save,
        other => {
            return Err(format!(
                "unknown op {other:?}; expected orbit, pan, zoom, integrator, model, effect, \
                 reset or save"
            ));
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_parse_and_bad_ones_say_why() {
        assert_eq!(
            parse(r#"{"op":"orbit","dx":3,"dy":-2.5}"#),
            Ok(Command::Orbit { dx: 3.0, dy: -2.5 })
        );
        assert_eq!(
            parse(r#"{"op":"integrator","value":"path"}"#),
            Ok(Command::Integrator(IntegratorKind::Path))
        );
        assert_eq!(
            parse(r#"{"op":"effect","name":"shadows","on":false}"#),
            Ok(Command::Effect {
                name: "shadows".into(),
                on: false
            })
        );
        let err = |m: &str| parse(m).err().unwrap_or_default();
        assert!(err("{oops").starts_with("not JSON"));
        assert_eq!(err("[1]"), "a message is a JSON object with an `op`");
        assert_eq!(err(r#"{"op":"orbit","dx":1}"#), "`dy` must be a number");
        assert_eq!(
            err(r#"{"op":"zoom","steps":1e300}"#),
            "`steps` must be a finite number of f32 range"
        );
        assert!(err(r#"{"op":"fly"}"#).starts_with("unknown op \"fly\""));
        assert!(err(r#"{"op":"model","value":"cook"}"#).contains("phong or blinn"));
    }
}
