//! Reading robot models: the URDF and MJCF importers, the models bundled with treedyn, mesh
//! files with their mass properties, and COLLADA meshes for URDF collision geometry.

pub mod bundled;
pub mod collada;
pub mod mesh;
pub mod mjcf;
pub mod urdf;

use crate::error::{Error, Result};

/// The text of the model file `path`. A file that is not UTF-8 (a Latin-1 comment, say) is the
/// error `not_utf8(line, message)` builds, naming the line and the first offending byte.
pub(crate) fn read_text(path: &str, not_utf8: impl FnOnce(u32, String) -> Error) -> Result<String> {
    let bytes = std::fs::read(path).map_err(|e| Error::Io { path: path.into(), message: e.to_string() })?;
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let bytes = e.as_bytes();
        let line = 1 + bytes[..at].iter().filter(|&&b| b == b'\n').count();
        let message = format!("is not UTF-8 text (byte 0x{:02x}): save it as UTF-8", bytes.get(at).copied().unwrap_or(0));
        not_utf8(u32::try_from(line).unwrap_or(u32::MAX), message)
    })
}

/// Parses XML text (named `source` in messages) into a document. The parser refuses DTDs (entity
/// expansion is a way to blow up memory), which the error says plainly, with `what` (e.g. `a
/// URDF`) for the kind of file that needs none.
pub(crate) fn parse_xml<'x>(xml: &'x str, source: &str, what: &str) -> Result<roxmltree::Document<'x>> {
    roxmltree::Document::parse(xml).map_err(|e| match e {
        roxmltree::Error::DtdDetected => Error::Xml {
            source: source.into(),
            line: xml.find("<!DOCTYPE").map_or(1, |k| 1 + xml[..k].matches('\n').count() as u32),
            message: format!("a DOCTYPE declaration (DTD) is not supported: remove it, {what} needs none"),
        },
        e => Error::Xml { source: source.into(), line: e.pos().row, message: e.to_string() },
    })
}
