use crate::serve_support::*;
use serde_json::{Value, json};

fn key<'a>(keys: &'a Value, name: &str) -> &'a Value {
    keys["keys"]
        .as_array()
        .unwrap()
        .iter()
        .find(|k| k["name"] == name)
        .unwrap_or_else(|| panic!("{name} in /api/keys"))
}

/// A name key lists its values (a select on the page); the texts are plain, the docs'
/// Markdown stays under `markdown`.
#[test]
fn keys_give_choices_and_plain_text() {
    let s = start(&data_dir("keys"), &[]);
    let keys = get(&s.addr, "/api/keys").json();
    let choices = |name: &str| key(&keys, name)["choices"].clone();
    assert_eq!(
        choices("model"),
        json!(["linear", "nonlinear", "multibody", "spatial"])
    );
    assert_eq!(choices("solver.method"), json!(["auto", "dp5", "dop853"]));
    assert_eq!(choices("stop.slip"), json!(["true", "false"]));
    for number_or_table in ["input.force", "control.q", "components", "input.push"] {
        assert_eq!(choices(number_or_table), Value::Null, "{number_or_table}");
    }
    let model = key(&keys, "model");
    assert_eq!(model["default"], "\"nonlinear\"");
    assert!(model["markdown"]["allowed"].as_str().unwrap().contains('`'));
    for k in keys["keys"].as_array().unwrap() {
        for field in ["doc", "allowed", "default"] {
            let t = k[field].as_str().expect("a text");
            assert!(
                !t.contains('`') && !t.contains("]("),
                "{}: {field} {t:?}",
                k["name"]
            );
        }
    }
}
