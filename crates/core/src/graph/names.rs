//! Road names and signs for turn-by-turn steps: per directed edge a label (name, ref,
//! destination signs, turn lanes) whose texts live once in a deduplicated string table,
//! plus the motorway exits tagged on nodes.
//!
//! Labels are deduplicated too: the edges of one way (and usually of both its directions)
//! share a label, so a country with a million edges carries only as many labels as it has
//! distinct name/ref/sign combinations.

use std::collections::HashMap;

use super::RoadGraph;
use crate::osm::WayLabels;

/// String id of the empty string (every table starts with it).
pub const NO_STRING: u32 = 0;

/// The texts of one directed edge, as string ids ([`NO_STRING`] where untagged).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub struct EdgeLabel {
    /// `name`
    pub name: u32,
    /// `ref` (road numbers such as `A1;E45`, kept as tagged).
    pub reference: u32,
    /// `destination` (or `destination:forward|backward` for this direction).
    pub destination: u32,
    /// `destination:ref` (idem).
    pub destination_ref: u32,
    /// `turn:lanes` for this direction, e.g. `left|through|through;right`.
    pub turn_lanes: u32,
}

/// A motorway exit: `highway=motorway_junction` with its `ref` and `name`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NodeExit {
    pub node: u32,
    pub reference: u32,
    pub name: u32,
}

/// Interns strings and labels while the graph is assembled, then moves them into the
/// graph's arrays.
#[derive(Debug, Default)]
pub struct NameTableBuilder {
    strings: HashMap<String, u32>,
    string_start: Vec<u32>,
    string_bytes: Vec<u8>,
    labels: HashMap<(EdgeLabel, Vec<[u32; 2]>), u32>,
    label_list: Vec<EdgeLabel>,
    lang_start: Vec<u32>,
    langs: Vec<[u32; 2]>,
}

impl NameTableBuilder {
    pub fn new() -> Self {
        let mut b = NameTableBuilder {
            string_start: vec![0],
            lang_start: vec![0],
            ..NameTableBuilder::default()
        };
        b.intern("");
        b.label(EdgeLabel::default(), Vec::new());
        b
    }

    pub fn intern(&mut self, text: &str) -> u32 {
        if let Some(&id) = self.strings.get(text) {
            return id;
        }
        let id = self.strings.len() as u32;
        self.string_bytes.extend_from_slice(text.as_bytes());
        self.string_start.push(self.string_bytes.len() as u32);
        self.strings.insert(text.to_string(), id);
        id
    }

    fn intern_opt(&mut self, text: Option<&String>) -> u32 {
        text.map_or(NO_STRING, |t| self.intern(t))
    }

    fn label(&mut self, label: EdgeLabel, langs: Vec<[u32; 2]>) -> u32 {
        let key = (label, langs);
        if let Some(&id) = self.labels.get(&key) {
            return id;
        }
        let id = self.label_list.len() as u32;
        self.label_list.push(key.0);
        self.langs.extend_from_slice(&key.1);
        self.lang_start.push(self.langs.len() as u32);
        self.labels.insert(key, id);
        id
    }

    /// The label id of a way driven `reversed` (against its node order) or not.
    pub fn way_label(&mut self, way: &WayLabels, reversed: bool) -> u32 {
        let d = usize::from(reversed);
        let label = EdgeLabel {
            name: self.intern_opt(way.name.as_ref()),
            reference: self.intern_opt(way.reference.as_ref()),
            destination: self.intern_opt(way.destination[d].as_ref()),
            destination_ref: self.intern_opt(way.destination_ref[d].as_ref()),
            turn_lanes: self.intern_opt(way.turn_lanes[d].as_ref()),
        };
        let langs = way
            .names_by_language
            .iter()
            .map(|(lang, name)| [self.intern(lang), self.intern(name)])
            .collect();
        self.label(label, langs)
    }

    /// Moves the tables into `g` (its `edge_label` and `exits` are filled by the caller).
    pub fn finish_into(self, g: &mut RoadGraph) {
        g.string_start = self.string_start;
        g.string_bytes = self.string_bytes;
        g.labels = self.label_list;
        g.label_lang_start = self.lang_start;
        g.label_langs = self.langs;
    }
}

impl RoadGraph {
    /// Text of a string id; `""` for [`NO_STRING`] or an id out of range.
    pub fn string(&self, id: u32) -> &str {
        let i = id as usize;
        let (Some(&a), Some(&b)) = (self.string_start.get(i), self.string_start.get(i + 1)) else {
            return "";
        };
        self.string_bytes
            .get(a as usize..b as usize)
            .and_then(|bytes| std::str::from_utf8(bytes).ok())
            .unwrap_or("")
    }

    /// The label of an edge (all empty on a graph without names).
    pub fn edge_label(&self, edge: u32) -> EdgeLabel {
        self.edge_label
            .get(edge as usize)
            .and_then(|&l| self.labels.get(l as usize))
            .copied()
            .unwrap_or_default()
    }

    pub fn edge_name(&self, edge: u32) -> &str {
        self.string(self.edge_label(edge).name)
    }

    pub fn edge_ref(&self, edge: u32) -> &str {
        self.string(self.edge_label(edge).reference)
    }

    /// `name:<language>` of the edge's way, or `name` where that language is untagged.
    pub fn edge_name_in(&self, edge: u32, language: &str) -> &str {
        let Some(&label) = self.edge_label.get(edge as usize) else {
            return "";
        };
        let l = label as usize;
        if let (Some(&a), Some(&b)) = (
            self.label_lang_start.get(l),
            self.label_lang_start.get(l + 1),
        ) && let Some(langs) = self.label_langs.get(a as usize..b as usize)
            && let Some(&[_, name]) = langs
                .iter()
                .find(|[lang, _]| self.string(*lang) == language)
        {
            return self.string(name);
        }
        self.edge_name(edge)
    }

    /// The motorway exit tagged on a node.
    pub fn node_exit(&self, node: u32) -> Option<NodeExit> {
        self.exits
            .binary_search_by_key(&node, |x| x.node)
            .ok()
            .map(|i| self.exits[i])
    }

    /// Checks the name tables fit together (part of [`RoadGraph::validate`]).
    pub(super) fn validate_names(&self) -> Result<(), String> {
        let m = self.num_edges();
        if !self.edge_label.is_empty() && self.edge_label.len() != m {
            return Err(format!(
                "edge_label has {} entries, expected 0 or {m}",
                self.edge_label.len()
            ));
        }
        let offsets_ok = |v: &[u32], end: usize| {
            v.first() == Some(&0)
                && v.windows(2).all(|w| w[0] <= w[1])
                && v.last().map(|&x| x as usize) == Some(end)
        };
        let strings = self.string_start.len().saturating_sub(1);
        if !self.string_start.is_empty() || !self.string_bytes.is_empty() {
            if !offsets_ok(&self.string_start, self.string_bytes.len()) {
                return Err("string_start is not a valid offset array".into());
            }
            for w in self.string_start.windows(2) {
                if std::str::from_utf8(&self.string_bytes[w[0] as usize..w[1] as usize]).is_err() {
                    return Err("a road name is not valid UTF-8".into());
                }
            }
        }
        let labels = self.labels.len();
        if (labels > 0 || !self.label_lang_start.is_empty())
            && (self.label_lang_start.len() != labels + 1
                || !offsets_ok(&self.label_lang_start, self.label_langs.len()))
        {
            return Err("label_lang_start is not a valid offset array".into());
        }
        let string_ok = |id: u32| (id as usize) < strings.max(1);
        for l in &self.labels {
            let ids = [
                l.name,
                l.reference,
                l.destination,
                l.destination_ref,
                l.turn_lanes,
            ];
            if !ids.into_iter().all(string_ok) {
                return Err("a road label refers to a string out of range".into());
            }
        }
        if !self.label_langs.iter().flatten().all(|&id| string_ok(id)) {
            return Err("a translated name refers to a string out of range".into());
        }
        if self.edge_label.iter().any(|&l| l as usize >= labels) {
            return Err("an edge refers to a label out of range".into());
        }
        if self.exits.windows(2).any(|w| w[0].node >= w[1].node) {
            return Err("exits are not sorted by node".into());
        }
        for x in &self.exits {
            if x.node as usize >= self.num_nodes() || !string_ok(x.reference) || !string_ok(x.name)
            {
                return Err("an exit refers to a node or string out of range".into());
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strings_and_labels_are_shared() {
        let mut b = NameTableBuilder::new();
        let w = WayLabels {
            name: Some("High Street".into()),
            names_by_language: vec![("en".into(), "High Street".into())],
            ..WayLabels::default()
        };
        let a = b.way_label(&w, false);
        assert_eq!(b.way_label(&w, true), a);
        assert_eq!(b.way_label(&WayLabels::default(), false), 0);
        let mut g = RoadGraph::default();
        b.finish_into(&mut g);
        // "", "High Street", "en"
        assert_eq!(g.string_start.len(), 4);
        g.edge_label = vec![a];
        assert_eq!(g.labels[a as usize].name, 1);
        assert_eq!(g.string(1), "High Street");
        assert_eq!(g.string(99), "");
    }
}
