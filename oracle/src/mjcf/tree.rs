//! The XML of a model as an owned element tree, with every `<include>`
//! replaced by the children of the included file's `<mujoco>` root.

use crate::error::{OracleError, Result};
use crate::model::Location;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// An XML element with its attributes, children and source location.
#[derive(Clone, Debug)]
pub(crate) struct Element {
    pub tag: String,
    pub attrs: Vec<(String, String)>,
    pub children: Vec<Element>,
    pub loc: Location,
}

impl Element {
    /// The element's own value of attribute `name`.
    pub fn own(&self, name: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(k, _)| k == name)
            .map(|(_, v)| v.as_str())
    }

    /// An error about this element.
    pub fn error(&self, message: impl Into<String>) -> OracleError {
        OracleError::Element {
            loc: self.loc.clone(),
            element: self.tag.clone(),
            message: message.into(),
        }
    }
}

/// Reads `path` and expands includes (resolved relative to the directory of
/// the main file, as MuJoCo does). The root must be `<mujoco>`.
pub(crate) fn load(path: &Path) -> Result<Element> {
    let text = std::fs::read_to_string(path).map_err(|reason| OracleError::Io {
        path: path.to_path_buf(),
        reason,
    })?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let mut stack = vec![canonical(path)];
    parse(&text, path, &dir, &mut stack)
}

/// Parses `text` as the model file `path`; includes resolve against `dir`.
pub(crate) fn parse_text(text: &str, path: &Path, dir: &Path) -> Result<Element> {
    let mut stack = vec![canonical(path)];
    parse(text, path, dir, &mut stack)
}

fn canonical(p: &Path) -> PathBuf {
    std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf())
}

fn parse(text: &str, path: &Path, dir: &Path, stack: &mut Vec<PathBuf>) -> Result<Element> {
    let doc = roxmltree::Document::parse(text).map_err(|e| OracleError::Xml {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    let file = Arc::new(path.to_path_buf());
    let root = doc.root_element();
    let el = convert(&doc, root, &file, dir, stack)?;
    if el.tag != "mujoco" {
        return Err(el.error("the root element must be <mujoco>"));
    }
    Ok(el)
}

fn convert(
    doc: &roxmltree::Document,
    node: roxmltree::Node,
    file: &Arc<PathBuf>,
    dir: &Path,
    stack: &mut Vec<PathBuf>,
) -> Result<Element> {
    let loc = Location {
        file: file.clone(),
        line: doc.text_pos_at(node.range().start).row,
    };
    let mut el = Element {
        tag: node.tag_name().name().to_string(),
        attrs: node
            .attributes()
            .map(|a| (a.name().to_string(), a.value().to_string()))
            .collect(),
        children: Vec::new(),
        loc,
    };
    for child in node.children().filter(|n| n.is_element()) {
        if child.tag_name().name() == "include" {
            let inc = convert(doc, child, file, dir, stack)?;
            el.children.extend(include(&inc, dir, stack)?);
        } else {
            el.children.push(convert(doc, child, file, dir, stack)?);
        }
    }
    Ok(el)
}

fn include(inc: &Element, dir: &Path, stack: &mut Vec<PathBuf>) -> Result<Vec<Element>> {
    if let Some((k, _)) = inc.attrs.iter().find(|(k, _)| k != "file") {
        return Err(inc.error(format!("unknown attribute '{k}'")));
    }
    let name = inc
        .own("file")
        .ok_or_else(|| inc.error("missing attribute 'file'"))?;
    let path = dir.join(name);
    let key = canonical(&path);
    if stack.contains(&key) {
        return Err(inc.error(format!("include cycle: '{}' includes itself", name)));
    }
    let text = std::fs::read_to_string(&path).map_err(|e| {
        inc.error(format!(
            "cannot read included file '{}': {e}",
            path.display()
        ))
    })?;
    stack.push(key);
    let root = parse(&text, &path, dir, stack)?;
    stack.pop();
    Ok(root.children)
}
