//! OSM XML reader (the `.osm` format the OSM editors write), for hand-written fixtures.
//! Streams with `quick-xml` into the same [`Collector`] the PBF reader uses.

use std::path::Path;

use quick_xml::XmlVersion;
use quick_xml::events::{BytesStart, Event};

use super::{Collector, MemberType, OsmData, OsmError};

#[derive(Default)]
struct Pending {
    kind: Option<ElementKind>,
    id: i64,
    lon: f64,
    lat: f64,
    tags: Vec<(String, String)>,
    refs: Vec<i64>,
    members: Vec<(MemberType, i64, String)>,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum ElementKind {
    Node,
    Way,
    Relation,
}

fn attrs(e: &BytesStart<'_>) -> Result<Vec<(String, String)>, String> {
    let mut out = Vec::new();
    for a in e.attributes() {
        let a = a.map_err(|err| err.to_string())?;
        let key = <str as ToOwned>::to_owned(a.key.as_ref());
        let value = a
            .normalized_value(XmlVersion::Implicit1_0)
            .map_err(|err| err.to_string())?
            .into_owned();
        out.push((key, value));
    }
    Ok(out)
}

fn attr<'a>(attrs: &'a [(String, String)], key: &str, element: &str) -> Result<&'a str, String> {
    attrs
        .iter()
        .find(|(k, _)| k == key)
        .map(|(_, v)| v.as_str())
        .ok_or_else(|| format!("<{element}> without attribute `{key}`"))
}

fn parse<T: std::str::FromStr>(value: &str, key: &str, element: &str) -> Result<T, String> {
    value
        .parse()
        .map_err(|_| format!("<{element}> attribute `{key}`=\"{value}\" is not a valid number"))
}

fn line_of(text: &[u8], byte: u64) -> usize {
    let end = (byte as usize).min(text.len());
    text[..end].iter().filter(|&&b| b == b'\n').count() + 1
}

pub fn read_xml(path: &Path) -> Result<OsmData, OsmError> {
    let text = std::fs::read(path).map_err(|source| OsmError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    read_xml_bytes(&text).map_err(|(byte, message)| OsmError::Xml {
        path: path.to_path_buf(),
        line: line_of(&text, byte),
        message,
    })
}

/// Parses OSM XML from memory; errors carry the byte offset where they were found.
pub fn read_xml_bytes(text: &[u8]) -> Result<OsmData, (u64, String)> {
    let mut reader = quick_xml::Reader::from_reader(text);
    let mut buf = Vec::new();
    let mut collector = Collector::new();
    let mut pending = Pending::default();
    // Whether `<osm>` was opened / closed: a file cut short must not pass for a whole one.
    let (mut osm_opened, mut osm_closed) = (false, false);
    loop {
        let position = reader.buffer_position();
        let event = reader
            .read_event_into(&mut buf)
            .map_err(|e| (reader.error_position(), e.to_string()))?;
        let wrap = |m: String| (position, m);
        match event {
            Event::Start(ref e) | Event::Empty(ref e) => {
                let is_empty = matches!(event, Event::Empty(_));
                let name = e.name();
                let name = <str as ToOwned>::to_owned(name.as_ref());
                let a = attrs(e).map_err(wrap)?;
                match name.as_str() {
                    "osm" => {
                        osm_opened = true;
                        osm_closed = is_empty;
                    }
                    "node" | "way" | "relation" => {
                        let kind = match name.as_str() {
                            "node" => ElementKind::Node,
                            "way" => ElementKind::Way,
                            _ => ElementKind::Relation,
                        };
                        pending = Pending {
                            kind: Some(kind),
                            id: parse(attr(&a, "id", &name).map_err(wrap)?, "id", &name)
                                .map_err(wrap)?,
                            ..Pending::default()
                        };
                        if kind == ElementKind::Node {
                            pending.lon =
                                parse(attr(&a, "lon", &name).map_err(wrap)?, "lon", &name)
                                    .map_err(wrap)?;
                            pending.lat =
                                parse(attr(&a, "lat", &name).map_err(wrap)?, "lat", &name)
                                    .map_err(wrap)?;
                            if !(-180.0..=180.0).contains(&pending.lon)
                                || !(-90.0..=90.0).contains(&pending.lat)
                            {
                                return Err(wrap(format!(
                                    "node {} has coordinates out of range",
                                    pending.id
                                )));
                            }
                        }
                        if is_empty {
                            flush(&mut collector, &mut pending);
                        }
                    }
                    "tag" if pending.kind.is_some() => {
                        let k = attr(&a, "k", "tag").map_err(wrap)?.to_string();
                        let v = attr(&a, "v", "tag").map_err(wrap)?.to_string();
                        pending.tags.push((k, v));
                    }
                    "nd" if pending.kind == Some(ElementKind::Way) => {
                        let r = parse(attr(&a, "ref", "nd").map_err(wrap)?, "ref", "nd")
                            .map_err(wrap)?;
                        pending.refs.push(r);
                    }
                    "member" if pending.kind == Some(ElementKind::Relation) => {
                        let ty = match attr(&a, "type", "member").map_err(wrap)? {
                            "node" => MemberType::Node,
                            "way" => MemberType::Way,
                            "relation" => MemberType::Relation,
                            other => {
                                return Err(wrap(format!("<member> has unknown type `{other}`")));
                            }
                        };
                        let r = parse(attr(&a, "ref", "member").map_err(wrap)?, "ref", "member")
                            .map_err(wrap)?;
                        let role = attr(&a, "role", "member").unwrap_or("").to_string();
                        pending.members.push((ty, r, role));
                    }
                    _ => {}
                }
            }
            Event::End(ref e) => {
                if matches!(e.name().as_ref(), "node" | "way" | "relation") {
                    flush(&mut collector, &mut pending);
                } else if e.name().as_ref() == "osm" {
                    osm_closed = true;
                }
            }
            Event::Eof if !osm_opened => {
                return Err((position, "no <osm> element: not an OSM XML file".into()));
            }
            Event::Eof if !osm_closed => {
                return Err((position, "the file ends before </osm> (truncated?)".into()));
            }
            Event::Eof => break,
            _ => {}
        }
        buf.clear();
    }
    Ok(collector.finish())
}

fn flush(c: &mut Collector, p: &mut Pending) {
    let Some(kind) = p.kind.take() else {
        return;
    };
    let tags: Vec<(&str, &str)> = p
        .tags
        .iter()
        .map(|(k, v)| (k.as_str(), v.as_str()))
        .collect();
    match kind {
        ElementKind::Node => c.node(p.id, p.lon, p.lat, &tags),
        ElementKind::Way => c.way(p.id, p.refs.iter().copied(), &tags),
        ElementKind::Relation => {
            let members: Vec<(MemberType, i64, &str)> = p
                .members
                .iter()
                .map(|(t, r, role)| (*t, *r, role.as_str()))
                .collect();
            c.relation(p.id, &members, &tags);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_nodes_ways_and_restrictions() {
        let xml = br#"<?xml version="1.0"?>
<osm version="0.6">
  <node id="1" lat="35.0" lon="14.0"/>
  <node id="2" lat="35.001" lon="14.0"><tag k="highway" v="stop"/><tag k="direction" v="forward"/></node>
  <node id="3" lat="35.002" lon="14.0"/>
  <way id="10"><nd ref="1"/><nd ref="2"/><nd ref="3"/><tag k="highway" v="residential"/></way>
  <way id="11"><nd ref="1"/><nd ref="3"/><tag k="highway" v="footway"/></way>
  <relation id="20"><member type="way" ref="10" role="from"/><member type="node" ref="3" role="via"/>
    <member type="way" ref="10" role="to"/><tag k="type" v="restriction"/><tag k="restriction" v="no_u_turn"/></relation>
</osm>"#;
        let d = read_xml_bytes(xml).unwrap();
        assert_eq!(d.node_ids, vec![1, 2, 3]);
        assert_eq!(d.ways.len(), 1);
        assert_eq!(d.ways[0].refs, vec![1, 2, 3]);
        assert_eq!(d.controls.len(), 1);
        assert_eq!(d.restrictions.len(), 1);
        assert_eq!(d.stats.ways_read, 2);
    }

    #[test]
    fn a_file_cut_short_is_an_error() {
        let xml = b"<?xml version=\"1.0\"?>\n<osm version=\"0.6\">\n  <node id=\"1\" lat=\"35\" lon=\"14\"/>\n";
        let (byte, msg) = read_xml_bytes(xml).unwrap_err();
        assert!(msg.contains("</osm>"), "{msg}");
        assert_eq!(line_of(xml, byte), 4);
        let (_, msg) = read_xml_bytes(b"").unwrap_err();
        assert!(msg.contains("no <osm>"), "{msg}");
        assert!(read_xml_bytes(b"<osm/>").is_ok());
    }

    #[test]
    fn bad_numbers_name_the_line() {
        let xml = b"<osm>\n<node id=\"x\" lat=\"1\" lon=\"2\"/>\n</osm>";
        let (byte, msg) = read_xml_bytes(xml).unwrap_err();
        assert_eq!(line_of(xml, byte), 2, "{msg}");
        assert!(msg.contains("id"), "{msg}");
    }
}
