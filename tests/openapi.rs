//! `openapi/openapi.json` is generated from the code; this test fails when it is stale.
//! Regenerate with `UPDATE_OPENAPI=1 cargo test --test openapi` (or `hexguard openapi`).

#[test]
fn openapi_json_is_up_to_date() {
    let generated = hexguard::api::openapi().to_pretty_json().unwrap() + "\n";
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/openapi/openapi.json");
    if std::env::var_os("UPDATE_OPENAPI").is_some() {
        std::fs::create_dir_all(concat!(env!("CARGO_MANIFEST_DIR"), "/openapi")).unwrap();
        std::fs::write(path, &generated).unwrap();
    }
    let committed = std::fs::read_to_string(path).unwrap_or_default();
    assert!(
        committed == generated,
        "openapi/openapi.json is stale: run `UPDATE_OPENAPI=1 cargo test --test openapi` and commit it"
    );
}

/// Every operation documents its responses, each with a description (OpenAPI requires one).
#[test]
fn every_response_has_a_description() {
    let spec: serde_json::Value =
        serde_json::from_str(&hexguard::api::openapi().to_json().unwrap()).unwrap();
    let paths = spec["paths"].as_object().unwrap();
    assert_eq!(paths.len(), 10);
    for (path, item) in paths {
        for (method, op) in item.as_object().unwrap() {
            for (code, res) in op["responses"].as_object().unwrap() {
                assert!(
                    res["description"].as_str().is_some_and(|d| !d.is_empty()),
                    "{method} {path} {code} has no description"
                );
            }
        }
    }
    assert!(
        !spec["info"]["license"]["name"]
            .as_str()
            .unwrap_or("")
            .is_empty()
    );
}
