//! `<default>` classes: nested, inheriting, selected by `class` and `childclass`.

use super::schema;
use super::tree::Element;
use crate::error::Result;
use std::collections::HashMap;

/// One default class: per element tag, the attributes it sets.
#[derive(Debug)]
struct Class {
    parent: Option<usize>,
    attrs: HashMap<String, Vec<(String, String)>>,
}

/// All default classes of a model; class 0 is `main`.
#[derive(Debug)]
pub(crate) struct Defaults {
    classes: Vec<Class>,
    by_name: HashMap<String, usize>,
}

impl Defaults {
    /// Reads every top-level `<default>` (merged into `main`) and its nested classes.
    pub fn parse(tops: &[&Element]) -> Result<Defaults> {
        let mut d = Defaults {
            classes: vec![Class {
                parent: None,
                attrs: HashMap::new(),
            }],
            by_name: HashMap::from([("main".to_string(), 0)]),
        };
        for top in tops {
            if let Some(c) = top.own("class").filter(|c| *c != "main") {
                return Err(top.error(format!("a top-level <default> is class 'main', not '{c}'")));
            }
            d.fill(top, 0)?;
        }
        Ok(d)
    }

    fn fill(&mut self, el: &Element, class: usize) -> Result<()> {
        for child in &el.children {
            if child.tag == "default" {
                let name = child
                    .own("class")
                    .ok_or_else(|| child.error("a nested <default> needs a 'class'"))?;
                if self.by_name.contains_key(name) {
                    return Err(child.error(format!("default class '{name}' defined twice")));
                }
                let id = self.classes.len();
                self.classes.push(Class {
                    parent: Some(class),
                    attrs: HashMap::new(),
                });
                self.by_name.insert(name.to_string(), id);
                self.fill(child, id)?;
                continue;
            }
            for (k, _) in &child.attrs {
                if k == "class" || k == "name" {
                    return Err(child.error(format!("attribute '{k}' is not allowed in a default")));
                }
                if schema::allows(&child.tag, k) == Some(false) {
                    return Err(child.error(format!("unknown attribute '{k}'")));
                }
            }
            self.classes[class]
                .attrs
                .entry(child.tag.clone())
                .or_default()
                .extend(child.attrs.iter().cloned());
        }
        Ok(())
    }

    /// The class named by `el`'s attribute `attr` (`class` or `childclass`), or `inherited`.
    pub fn select(&self, el: &Element, attr: &str, inherited: usize) -> Result<usize> {
        match el.own(attr) {
            None => Ok(inherited),
            Some(name) => self
                .by_name
                .get(name)
                .copied()
                .ok_or_else(|| el.error(format!("unknown default class '{name}'"))),
        }
    }

    /// The value class `class` (or an ancestor) gives attribute `attr` of `tag`.
    pub fn lookup(&self, class: usize, tag: &str, attr: &str) -> Option<&str> {
        let mut c = Some(class);
        while let Some(i) = c {
            let cl = &self.classes[i];
            let found = cl
                .attrs
                .get(tag)
                .and_then(|list| list.iter().rev().find(|(k, _)| k == attr));
            if let Some((_, v)) = found {
                return Some(v);
            }
            c = cl.parent;
        }
        None
    }
}

/// An element's attributes with its default class behind them.
pub(crate) struct View<'a> {
    pub el: &'a Element,
    defaults: &'a Defaults,
    class: usize,
    /// The tag whose defaults apply (an equality's defaults are `equality`).
    default_tag: &'a str,
}

impl<'a> View<'a> {
    /// A view of `el` under class `class`, checking its attributes against the schema.
    pub fn new(el: &'a Element, defaults: &'a Defaults, class: usize) -> Result<View<'a>> {
        Self::with_tag(el, defaults, class, &el.tag)
    }

    /// Like [`View::new`] with defaults taken from `default_tag`.
    pub fn with_tag(
        el: &'a Element,
        defaults: &'a Defaults,
        class: usize,
        default_tag: &'a str,
    ) -> Result<View<'a>> {
        for (k, _) in &el.attrs {
            if schema::allows(&el.tag, k) == Some(false) {
                return Err(el.error(format!("unknown attribute '{k}'")));
            }
        }
        let class = defaults.select(el, "class", class)?;
        Ok(View {
            el,
            defaults,
            class,
            default_tag,
        })
    }

    /// The element's value of `attr`, else its class's.
    pub fn get(&self, attr: &str) -> Option<&'a str> {
        self.el
            .own(attr)
            .or_else(|| self.defaults.lookup(self.class, self.default_tag, attr))
    }
}
