//! The MJCF document as a tree of elements that remember their file and line, with every
//! `<include>` replaced by the children of the included file's root element (as MuJoCo does:
//! a path is tried relative to the main file's folder first, then relative to the including
//! file's folder; a file included twice is an error). Numbers are read here, each error naming
//! the file, the line and the element.

use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::rc::Rc;

use crate::error::{Error, Result};

/// One XML element of the (include-expanded) document.
#[derive(Clone, Debug)]
pub(crate) struct Elem {
    /// The tag, e.g. `body`.
    pub tag: String,
    /// The attributes in document order.
    pub attrs: Vec<(String, String)>,
    /// The child elements in document order (text and comments dropped).
    pub children: Vec<Elem>,
    /// The file the element is written in (the main file's name, or `<string>`).
    pub file: Rc<str>,
    /// Its line in that file (1-based).
    pub line: u32,
}

impl Elem {
    /// The value of attribute `name`.
    pub fn attr(&self, name: &str) -> Option<&str> {
        self.attrs.iter().find(|(k, _)| k == name).map(|(_, v)| v.as_str())
    }
    /// The children with tag `tag`.
    pub fn children_named<'s>(&'s self, tag: &'s str) -> impl Iterator<Item = &'s Elem> + 's {
        self.children.iter().filter(move |c| c.tag == tag)
    }
    /// How errors name the element: `joint 'knee'`, or `<joint>` when it has no name.
    pub fn describe(&self) -> String {
        match self.attr("name") {
            Some(n) => format!("{} '{n}'", self.tag),
            None => format!("<{}>", self.tag),
        }
    }
    /// An [`Error::Mjcf`] at this element.
    pub fn err(&self, message: impl Into<String>) -> Error {
        Error::Mjcf { source: self.file.to_string(), line: Some(self.line), element: self.describe(), message: message.into() }
    }
    /// Refuses attributes outside `known` (a misspelt attribute would otherwise be silently ignored).
    pub fn check_attrs(&self, known: &[&str]) -> Result<()> {
        for (k, _) in &self.attrs {
            if !known.contains(&k.as_str()) {
                return Err(self.err(format!("unknown attribute '{k}' of <{}> (known: {})", self.tag, known.join(", "))));
            }
        }
        Ok(())
    }
    /// The numbers of `text`, the value of attribute `attr` written in this element (or in a
    /// default class it inherits from): at least `min` and at most `max` of them, each finite.
    pub fn parse_nums(&self, attr: &str, text: &str, min: usize, max: usize) -> Result<Vec<f64>> {
        let mut out = Vec::new();
        for tok in text.split_whitespace() {
            match tok.parse::<f64>() {
                Ok(x) if x.is_finite() => out.push(x),
                Ok(_) => return Err(self.err(format!("{attr} '{tok}' is not a finite number"))),
                Err(_) => return Err(self.err(format!("{attr} '{tok}' is not a number"))),
            }
        }
        if out.len() < min || out.len() > max {
            let want = if min == max { format!("{min}") } else { format!("{min} to {max}") };
            return Err(self.err(format!("{attr} '{text}' has {} numbers, expected {want}", out.len())));
        }
        Ok(out)
    }
    /// A keyword attribute, one of `choices`.
    pub fn keyword(&self, attr: &str, choices: &[&str]) -> Result<Option<String>> {
        let Some(text) = self.attr(attr) else { return Ok(None) };
        let t = text.trim();
        if choices.contains(&t) {
            Ok(Some(t.to_string()))
        } else {
            Err(self.err(format!("{attr} '{text}' is not one of {}", choices.join(", "))))
        }
    }
    /// A boolean attribute (`true` / `false`).
    pub fn boolean(&self, attr: &str) -> Result<Option<bool>> {
        Ok(self.keyword(attr, &["true", "false"])?.map(|t| t == "true"))
    }
}

/// Typed values of attributes, wherever their text is written: in the element itself ([`Elem`]),
/// or in a default class it inherits from ([`super::defaults::Resolved`]). Errors name the
/// element that wrote the text.
pub(crate) trait Attributes {
    /// The text of attribute `attr` and the element it is written in.
    fn text_of(&self, attr: &str) -> Option<(&Elem, &str)>;
    /// `min..=max` finite numbers of attribute `attr`.
    fn nums(&self, attr: &str, min: usize, max: usize) -> Result<Option<Vec<f64>>> {
        match self.text_of(attr) {
            None => Ok(None),
            Some((src, t)) => Ok(Some(src.parse_nums(attr, t, min, max)?)),
        }
    }
    /// Exactly `N` numbers.
    fn array<const N: usize>(&self, attr: &str) -> Result<Option<[f64; N]>> {
        Ok(self.nums(attr, N, N)?.map(|v| {
            let mut a = [0.0; N];
            a.copy_from_slice(&v);
            a
        }))
    }
    /// One number.
    fn num(&self, attr: &str) -> Result<Option<f64>> {
        Ok(self.nums(attr, 1, 1)?.map(|v| v[0]))
    }
    /// An integer.
    fn int(&self, attr: &str) -> Result<Option<i64>> {
        match self.text_of(attr) {
            None => Ok(None),
            Some((src, t)) => t.trim().parse::<i64>().map(Some).map_err(|_| src.err(format!("{attr} '{t}' is not an integer"))),
        }
    }
}

impl Attributes for Elem {
    fn text_of(&self, attr: &str) -> Option<(&Elem, &str)> {
        self.attr(attr).map(|t| (self, t))
    }
}

/// Reads an MJCF document: parses `xml` (named `source` in messages) and expands its includes,
/// relative to `dir` (the main file's folder, or the working directory for a string); each
/// included file's path (as found: `dir` or the including file's folder joined with the written
/// path) is pushed onto `files`, in the order read.
pub(crate) fn load(xml: &str, source: &str, dir: &Path, files: &mut Vec<PathBuf>) -> Result<Elem> {
    let mut loader = Loader { main_dir: dir.to_path_buf(), included: HashSet::new(), files };
    let mut root = parse(xml, source)?;
    loader.expand(&mut root, dir)?;
    Ok(root)
}

/// The text of the file `path`; a file that is not UTF-8 is an error naming the line and byte.
pub(crate) fn read_text(path: &str) -> Result<String> {
    crate::io::read_text(path, |line, message| Error::Mjcf { source: path.into(), line: Some(line), element: "file".into(), message })
}

/// Parses one XML text into an [`Elem`] tree.
fn parse(xml: &str, source: &str) -> Result<Elem> {
    let doc = crate::io::parse_xml(xml, source, "an MJCF file")?;
    let file: Rc<str> = Rc::from(source);
    fn convert(doc: &roxmltree::Document, n: roxmltree::Node, file: &Rc<str>) -> Elem {
        Elem {
            tag: n.tag_name().name().to_string(),
            attrs: n.attributes().map(|a| (a.name().to_string(), a.value().to_string())).collect(),
            children: n.children().filter(|c| c.is_element()).map(|c| convert(doc, c, file)).collect(),
            file: file.clone(),
            line: doc.text_pos_at(n.range().start).row,
        }
    }
    Ok(convert(&doc, doc.root_element(), &file))
}

struct Loader<'f> {
    main_dir: PathBuf,
    /// Every file included so far (as resolved), to refuse a second inclusion (and cycles).
    included: HashSet<PathBuf>,
    /// The included files' paths as found, in the order read.
    files: &'f mut Vec<PathBuf>,
}

impl Loader<'_> {
    /// Replaces the `<include>` elements below `e` (written in a file of folder `dir`).
    fn expand(&mut self, e: &mut Elem, dir: &Path) -> Result<()> {
        let mut out = Vec::with_capacity(e.children.len());
        for mut c in std::mem::take(&mut e.children) {
            if !c.tag.eq_ignore_ascii_case("include") {
                self.expand(&mut c, dir)?;
                out.push(c);
                continue;
            }
            if !c.children.is_empty() {
                return Err(c.err("an <include> cannot have children"));
            }
            c.check_attrs(&["file"])?;
            let file = c.attr("file").ok_or_else(|| c.err("has no 'file' attribute"))?;
            let given = Path::new(file);
            let candidates: Vec<PathBuf> =
                if given.is_absolute() { vec![given.to_path_buf()] } else { vec![self.main_dir.join(given), dir.join(given)] };
            let Some(path) = candidates.iter().find(|p| p.is_file()).cloned() else {
                let tried: Vec<String> = candidates.iter().map(|p| format!("'{}'", p.display())).collect();
                return Err(c.err(format!("included file '{file}' not found (tried {})", tried.join(" and "))));
            };
            let key = std::fs::canonicalize(&path).unwrap_or_else(|_| path.clone());
            if !self.included.insert(key) {
                return Err(c.err(format!("file '{}' is already included (a file can be included once)", path.display())));
            }
            let name = path.to_string_lossy().into_owned();
            let text = read_text(&name)?;
            self.files.push(path.clone());
            let mut root = parse(&text, &name)?;
            if root.children.is_empty() {
                return Err(c.err(format!("included file '{name}' is empty (its root element has no children)")));
            }
            let next_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
            self.expand(&mut root, &next_dir)?;
            out.extend(root.children);
        }
        e.children = out;
        Ok(())
    }
}
