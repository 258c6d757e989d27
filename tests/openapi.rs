//! `openapi/openapi.json` is generated from the code; this test fails when it is stale.
//! Regenerate with `UPDATE_OPENAPI=1 cargo test --test openapi` (or `hexguard openapi`).

#[test]
fn openapi_json_is_up_to_date() {
    let generated = hexguard::service::api::openapi().to_pretty_json().unwrap() + "\n";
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
        serde_json::from_str(&hexguard::service::api::openapi().to_json().unwrap()).unwrap();
    let paths = spec["paths"].as_object().unwrap();
    assert_eq!(paths.len(), 25);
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

mod common;

/// The example of every JSON request schema, posted to the served spec's own path, is
/// answered with a 2xx: a client can start from the document alone.
#[tokio::test]
async fn every_request_example_works() {
    let s = common::Server::default().await;
    let spec: serde_json::Value = common::client()
        .get(s.url("/openapi.json"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let mut posted = 0;
    for (path, item) in spec["paths"].as_object().unwrap() {
        let Some(op) = item.get("post") else { continue };
        let content = &op["requestBody"]["content"];
        // An optional body is one of the schema or null.
        let schema = &content["application/json"]["schema"];
        let reference = schema["$ref"]
            .as_str()
            .or_else(|| schema["oneOf"][0]["$ref"].as_str())
            .unwrap();
        let name = reference.rsplit('/').next().unwrap();
        let example = &spec["components"]["schemas"][name]["example"];
        assert!(example.is_object(), "{name} has no example");
        // A path of one screening: the screening example's own.
        let path = match path.split_once("{id}") {
            Some((head, tail)) => format!("{head}{}{tail}", screening(&s, &spec).await),
            None => path.clone(),
        };
        let (status, _, body) = common::post(&s, &path, &example.to_string()).await;
        assert!(
            (200..300).contains(&status),
            "{path} with {name}'s example: {status} {body}"
        );
        posted += 1;
    }
    assert_eq!(posted, 12);
}

/// A screening made from the `ScreeningRequest` example; its id.
async fn screening(s: &common::Server, spec: &serde_json::Value) -> String {
    let example = &spec["components"]["schemas"]["ScreeningRequest"]["example"];
    let (status, _, body) = common::post(s, "/v1/screenings", &example.to_string()).await;
    assert_eq!(status, 202, "{body}");
    body["id"].as_str().unwrap().to_string()
}

/// Descriptions speak to a client: no references to internal documents, every 3-vector says
/// it has three items, the document names its server.
#[test]
fn descriptions_and_shapes_are_for_clients() {
    let text = hexguard::service::api::openapi().to_json().unwrap();
    let spec: serde_json::Value = serde_json::from_str(&text).unwrap();
    for needle in [
        "BRIEF",
        "papers/",
        "6x3 report",
        "the paper",
        "Figure 2",
        "section 6",
    ] {
        assert!(!text.contains(needle), "the document mentions '{needle}'");
    }
    let schemas = &spec["components"]["schemas"];
    for (schema, field) in [
        ("LegDescription", "base_joint_m"),
        ("HingeDescription", "position_m"),
        ("WrenchDescription", "force_n"),
        ("PivotDescription", "center_base_m"),
    ] {
        let f = &schemas[schema]["properties"][field];
        assert_eq!(
            (f["minItems"].as_u64(), f["maxItems"].as_u64()),
            (Some(3), Some(3)),
            "{schema}.{field}"
        );
    }
    assert_eq!(
        schemas["CheckOptions"]["properties"]["series_every"]["minimum"],
        1
    );
    assert!(spec["servers"].as_array().is_some_and(|s| !s.is_empty()));
}
