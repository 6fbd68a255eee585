//! The committed `openapi.yaml` must be exactly what the code generates.
//! Regenerate with `ecoroute openapi > openapi.yaml`, or run this test with
//! `ECOROUTE_UPDATE_OPENAPI=1`.

use std::path::Path;

#[test]
fn committed_openapi_yaml_matches_the_code() {
    let generated = ecoroute::api::docs::openapi_yaml().expect("the document renders as YAML");
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("openapi.yaml");
    if std::env::var_os("ECOROUTE_UPDATE_OPENAPI").is_some() {
        std::fs::write(&path, &generated).expect("openapi.yaml is writable");
        return;
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        committed == generated,
        "openapi.yaml has drifted from the code: regenerate it with \
         `cargo run -- openapi > openapi.yaml` (or ECOROUTE_UPDATE_OPENAPI=1 cargo test --test openapi)"
    );
}

#[test]
fn document_lists_the_ops_endpoints() {
    let generated = ecoroute::api::docs::openapi_json().expect("the document renders as JSON");
    let doc: serde_json::Value = serde_json::from_str(&generated).expect("valid JSON");
    for path in ["/health", "/ready", "/metrics"] {
        assert!(
            doc["paths"][path].is_object(),
            "{path} is missing from the document"
        );
    }
}
