//! Deeply nested XML is refused with an error naming the file and the depth, not a stack
//! overflow (the probe: 10⁶ nested elements in a `modelDescription.xml`).

mod support;

use crankcheck_fmi2_import::xml::{MAX_XML_DEPTH, parse_document};
use crankcheck_fmi2_import::{Fmu, ImportError, read_model_description};

/// A document of `depth` nested `<a>` elements, one per line.
fn nested(depth: usize) -> String {
    let mut text = String::with_capacity(depth * 9);
    for _ in 0..depth {
        text.push_str("<a>\n");
    }
    for _ in 0..depth {
        text.push_str("</a>");
    }
    text
}

#[test]
fn the_depth_limit_is_256_levels_inclusive() {
    assert_eq!(MAX_XML_DEPTH, 256);
    let root = parse_document(&nested(256)).unwrap();
    // Walk down the 256 levels by hand: every level has exactly one child but the last.
    let mut element = &root;
    let mut levels = 1;
    while let Some(child) = element.children.first() {
        element = child;
        levels += 1;
    }
    assert_eq!(levels, 256);

    let err = parse_document(&nested(257)).unwrap_err();
    // The 257th `<a>` starts on line 257.
    assert_eq!(err.line, 257, "{err}");
    assert!(err.message.contains("256"), "{err}");
    // Empty elements count as a level too.
    let err = parse_document(&nested(256).replacen("</a>", "<b/></a>", 1)).unwrap_err();
    assert!(err.message.contains("<b>"), "{err}");
}

#[test]
fn a_million_nested_elements_are_an_error_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let folder = support::fixture_folder(dir.path(), "Deep", &nested(1_000_000), b"");
    let expected_path = folder.join("modelDescription.xml");
    for result in [
        read_model_description(&folder).map(|_| ()),
        Fmu::open(&folder).map(|_| ()),
    ] {
        let err = result.unwrap_err();
        let ImportError::ModelDescription { path, source } = &err else {
            panic!("unexpected error {err}");
        };
        assert!(path.ends_with("Deep/modelDescription.xml"), "{err}");
        assert_eq!(source.line, 257, "{err}");
        let shown = err.to_string();
        assert!(
            shown.starts_with(&expected_path.display().to_string()) && shown.contains("256"),
            "{shown}"
        );
    }
}
