//! A small, tolerant XML element tree on top of `quick-xml`, with line numbers.
//!
//! FMI and SSP files written by real tools carry vendor annotations, unknown attributes and
//! elements, and namespace prefixes that vary from tool to tool. This tree keeps every element
//! with its *local* name (prefix stripped), its attributes (local names, `xmlns` declarations
//! dropped) and the line it starts on, so that the typed readers above it can ignore what they do
//! not know and name the element and line of everything they refuse.
//!
//! Limits, for files from untrusted sources:
//! - **Depth**: elements nested deeper than [`MAX_XML_DEPTH`] (256) levels are refused with an
//!   error naming the line and the depth. The parser keeps its open elements on a heap stack
//!   and is not recursive; the limit bounds the depth of the tree it returns, so that the
//!   tree's own recursive drop, clone and comparison stay a few hundred frames deep however the
//!   file is made. FMI and SSP files nest less than 10 levels.
//! - **Size**: [`read_file`] reads regular files only (never a FIFO or a device, see
//!   `regular_file`) of at most [`MAX_XML_BYTES`] (128 MiB); the archive reader applies the same
//!   limit to an XML entry read into memory.

use quick_xml::XmlVersion;
use quick_xml::events::{BytesStart, Event};
use quick_xml::reader::Reader;

/// The deepest nesting of elements accepted: the root element is level 1.
pub const MAX_XML_DEPTH: usize = 256;

/// The largest XML file read into memory, in bytes (128 MiB).
pub const MAX_XML_BYTES: u64 = 128 << 20;

/// One XML element.
#[derive(Debug, Clone, PartialEq)]
pub struct Element {
    /// Local name (namespace prefix removed).
    pub name: String,
    /// Attributes in document order: (local name, unescaped value).
    pub attributes: Vec<(String, String)>,
    /// Child elements in document order.
    pub children: Vec<Element>,
    /// 1-based line of the element's start tag.
    pub line: usize,
}

/// A syntax error or a refused element/attribute, with its line.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("line {line}: {message}")]
pub struct XmlError {
    /// 1-based line.
    pub line: usize,
    /// What is wrong.
    pub message: String,
}

impl Element {
    /// Value of the attribute `name`, if present.
    pub fn attr(&self, name: &str) -> Option<&str> {
        self.attributes
            .iter()
            .find(|(k, _)| k == name)
            .map(|(_, v)| v.as_str())
    }

    /// Value of the required attribute `name`.
    pub fn required_attr(&self, name: &str) -> Result<&str, XmlError> {
        self.attr(name).ok_or_else(|| {
            self.error(format!(
                "<{}> lacks the required attribute `{name}`",
                self.name
            ))
        })
    }

    /// Parses the attribute `name` with `FromStr`, naming element, attribute and value on failure.
    pub fn parse_attr<T: std::str::FromStr>(&self, name: &str) -> Result<Option<T>, XmlError> {
        match self.attr(name) {
            None => Ok(None),
            Some(text) => text.trim().parse::<T>().map(Some).map_err(|_| {
                self.error(format!(
                    "<{}> attribute `{name}`: cannot read \"{text}\" as {}",
                    self.name,
                    short_type_name::<T>()
                ))
            }),
        }
    }

    /// Parses an `xs:boolean` attribute (`true`, `false`, `1`, `0`).
    pub fn bool_attr(&self, name: &str) -> Result<Option<bool>, XmlError> {
        match self.attr(name).map(str::trim) {
            None => Ok(None),
            Some("true") | Some("1") => Ok(Some(true)),
            Some("false") | Some("0") => Ok(Some(false)),
            Some(other) => Err(self.error(format!(
                "<{}> attribute `{name}`: expected true or false, found \"{other}\"",
                self.name
            ))),
        }
    }

    /// Child elements called `name`.
    pub fn children_named<'a>(&'a self, name: &'a str) -> impl Iterator<Item = &'a Element> + 'a {
        self.children.iter().filter(move |c| c.name == name)
    }

    /// First child element called `name`.
    pub fn child(&self, name: &str) -> Option<&Element> {
        self.children.iter().find(|c| c.name == name)
    }

    /// An error located at this element.
    pub fn error(&self, message: String) -> XmlError {
        XmlError {
            line: self.line,
            message,
        }
    }
}

fn short_type_name<T>() -> &'static str {
    let full = std::any::type_name::<T>();
    match full {
        "f64" | "f32" => "a real number",
        "u32" | "u64" | "usize" => "an unsigned integer",
        "i32" | "i64" => "an integer",
        _ => full,
    }
}

/// Counts lines incrementally while the reader moves forward.
struct LineCounter<'a> {
    text: &'a [u8],
    position: usize,
    line: usize,
}

impl LineCounter<'_> {
    fn line_at(&mut self, position: usize) -> usize {
        let position = position.min(self.text.len());
        if position >= self.position {
            self.line += self.text[self.position..position]
                .iter()
                .filter(|&&b| b == b'\n')
                .count();
            self.position = position;
        }
        self.line
    }

    /// Line of the first `<` at or after `position`.
    fn tag_line(&mut self, position: usize) -> usize {
        let start = position.min(self.text.len());
        let offset = self.text[start..]
            .iter()
            .position(|&b| b == b'<')
            .unwrap_or(0);
        self.line_at(start + offset)
    }
}

fn local(name: &str) -> String {
    match name.rsplit_once(':') {
        Some((_, local)) => local.to_string(),
        None => name.to_string(),
    }
}

fn element_from(start: &BytesStart<'_>, line: usize) -> Result<Element, XmlError> {
    let mut attributes = Vec::new();
    for attr in start.attributes().with_checks(false) {
        let attr = attr.map_err(|e| XmlError {
            line,
            message: format!("malformed attribute: {e}"),
        })?;
        let key = attr.key.as_ref();
        if key == "xmlns" || key.starts_with("xmlns:") {
            continue;
        }
        let value = attr
            .normalized_value(XmlVersion::Implicit1_0)
            .map_err(|e| XmlError {
                line,
                message: format!("attribute `{}`: cannot unescape value: {e}", key),
            })?;
        attributes.push((local(key), value.into_owned()));
    }
    Ok(Element {
        name: local(start.name().as_ref()),
        attributes,
        children: Vec::new(),
        line,
    })
}

/// Decodes the bytes of an XML file: UTF-8 (with or without byte-order mark) as it is; anything
/// else — in practice files declared `encoding="ISO-8859-1"` by some tools — as Latin-1, so a
/// stray byte never makes a file unreadable.
pub fn decode_bytes(bytes: Vec<u8>) -> String {
    match String::from_utf8(bytes) {
        Ok(text) => text,
        Err(e) => e.into_bytes().iter().map(|&b| char::from(b)).collect(),
    }
}

/// Reads an XML file with [`decode_bytes`]: a regular file of at most [`MAX_XML_BYTES`]; a
/// FIFO, a device or a folder is refused without being read (the error does not repeat the
/// path: the caller names it).
pub fn read_file(path: &std::path::Path) -> std::io::Result<String> {
    crate::regular_file::read(path, MAX_XML_BYTES).map(decode_bytes)
}

/// The error for an element opened at `line` below [`MAX_XML_DEPTH`] open elements.
fn too_deep(name: &str, line: usize) -> XmlError {
    XmlError {
        line,
        message: format!(
            "<{name}> is nested {} levels deep, deeper than the limit of {MAX_XML_DEPTH} levels",
            MAX_XML_DEPTH + 1
        ),
    }
}

/// Parses a whole document and returns its root element.
///
/// A leading UTF-8 byte-order mark is accepted; text content, comments and processing
/// instructions are dropped (the FMI and SSP readers need attributes and structure only).
/// Elements nested deeper than [`MAX_XML_DEPTH`] levels are an error.
pub fn parse_document(text: &str) -> Result<Element, XmlError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut reader = Reader::from_str(text);
    let mut lines = LineCounter {
        text: text.as_bytes(),
        position: 0,
        line: 1,
    };
    let mut stack: Vec<Element> = Vec::new();
    let mut root: Option<Element> = None;
    loop {
        let before = usize::try_from(reader.buffer_position()).unwrap_or(usize::MAX);
        let event = reader.read_event().map_err(|e| {
            let at = usize::try_from(reader.error_position()).unwrap_or(usize::MAX);
            XmlError {
                line: lines.line_at(at),
                message: format!("XML syntax error: {e}"),
            }
        })?;
        match event {
            Event::Start(start) => {
                let line = lines.tag_line(before);
                let element = element_from(&start, line)?;
                if stack.len() >= MAX_XML_DEPTH {
                    return Err(too_deep(&element.name, line));
                }
                stack.push(element);
            }
            Event::Empty(start) => {
                let line = lines.tag_line(before);
                let element = element_from(&start, line)?;
                if stack.len() >= MAX_XML_DEPTH {
                    return Err(too_deep(&element.name, line));
                }
                match stack.last_mut() {
                    Some(parent) => parent.children.push(element),
                    None if root.is_none() => root = Some(element),
                    None => {
                        return Err(XmlError {
                            line,
                            message: "a second root element".to_string(),
                        });
                    }
                }
            }
            Event::End(_) => {
                let line = lines.tag_line(before);
                let element = stack.pop().ok_or_else(|| XmlError {
                    line,
                    message: "closing tag without an opening tag".to_string(),
                })?;
                match stack.last_mut() {
                    Some(parent) => parent.children.push(element),
                    None if root.is_none() => root = Some(element),
                    None => {
                        return Err(XmlError {
                            line,
                            message: "a second root element".to_string(),
                        });
                    }
                }
            }
            Event::Eof => break,
            _ => {}
        }
    }
    if let Some(open) = stack.last() {
        return Err(open.error(format!("<{}> is never closed", open.name)));
    }
    root.ok_or_else(|| XmlError {
        line: 1,
        message: "the document has no root element".to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_local_names_attributes_and_lines() {
        let doc = "<?xml version=\"1.0\"?>\n<ssd:Root xmlns:ssd=\"urn:x\" a=\"1 &amp; 2\">\n  <ssd:Child b='x'/>\n\n  <Other>\n  </Other>\n</ssd:Root>\n";
        let root = parse_document(doc).unwrap();
        assert_eq!(root.name, "Root");
        assert_eq!(root.line, 2);
        assert_eq!(root.attributes, vec![("a".into(), "1 & 2".into())]);
        assert_eq!(root.children.len(), 2);
        assert_eq!(root.children[0].name, "Child");
        assert_eq!(root.children[0].line, 3);
        assert_eq!(root.children[1].name, "Other");
        assert_eq!(root.children[1].line, 5);
    }

    #[test]
    fn latin1_files_are_decoded() {
        let bytes = b"<?xml version=\"1.0\" encoding=\"ISO-8859-1\"?><a d=\"25 \xb0C\"/>".to_vec();
        let root = parse_document(&decode_bytes(bytes)).unwrap();
        assert_eq!(root.attr("d"), Some("25 \u{b0}C"));
        assert_eq!(decode_bytes("\u{b0}".as_bytes().to_vec()), "\u{b0}");
    }

    #[test]
    fn syntax_error_names_the_line() {
        let err = parse_document("<a>\n<b>\n</a>\n").unwrap_err();
        assert!(err.line >= 2, "{err}");
    }

    #[test]
    fn typed_attribute_errors_name_element_attribute_and_value() {
        let root = parse_document("<x>\n<V start=\"abc\" flag=\"yes\"/></x>").unwrap();
        let v = &root.children[0];
        let err = v.parse_attr::<f64>("start").unwrap_err();
        assert_eq!(err.line, 2);
        assert!(err.message.contains("`start`") && err.message.contains("abc"));
        let err = v.bool_attr("flag").unwrap_err();
        assert!(err.message.contains("yes"));
        assert_eq!(v.parse_attr::<f64>("missing").unwrap(), None);
    }
}
