//! The XML readers: an FMU's `modelDescription.xml`, SSP system descriptions and parameter sets.

use std::io::Write as _;
use std::path::Path;

use crankcheck_cosim::ssp::parse_ssd;
use crankcheck_fmi2_import::model_description::ModelDescription;

/// `ModelDescription::parse` on the bytes as text (the importer decodes the file first).
pub fn model_description(data: &[u8]) {
    let text = String::from_utf8_lossy(data);
    let _ = ModelDescription::parse(&text);
}

/// `parse_ssd` on the bytes as text. Relative `source` references resolve against a folder
/// that does not exist; an absolute one is read through the importer's bounded file reader.
pub fn ssd(data: &[u8]) {
    let text = String::from_utf8_lossy(data);
    let _ = parse_ssd(
        &text,
        Path::new("/nonexistent/crankcheck-fuzz"),
        Path::new("fuzz.ssd"),
    );
}

/// A valid system whose component binds the parameter set `p.ssv` beside it.
pub const SSD_BINDING_P_SSV: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" version="1.0" name="fuzz">
  <ssd:System name="sys">
    <ssd:Elements>
      <ssd:Component name="a" type="application/x-fmu-sharedlibrary" source="a.fmu">
        <ssd:Connectors>
          <ssd:Connector name="k" kind="parameter"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
        <ssd:ParameterBindings>
          <ssd:ParameterBinding source="p.ssv" prefix="a."/>
        </ssd:ParameterBindings>
      </ssd:Component>
    </ssd:Elements>
  </ssd:System>
</ssd:SystemStructureDescription>
"#;

/// The `.ssv` reader: the bytes written as `p.ssv` beside a fixed system that binds it, read
/// through `parse_ssd` (the parameter-set reader has no entry point of its own).
pub fn ssv(data: &[u8]) {
    let Ok(base) = tempfile::tempdir() else {
        return;
    };
    let written =
        std::fs::File::create(base.path().join("p.ssv")).and_then(|mut file| file.write_all(data));
    if written.is_err() {
        return;
    }
    let _ = parse_ssd(SSD_BINDING_P_SSV, base.path(), Path::new("fuzz.ssd"));
}
