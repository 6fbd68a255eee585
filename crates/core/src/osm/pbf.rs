//! OSM PBF reader on `osmpbf`, decoding blobs in parallel (rayon), each into its own
//! [`Collector`]. `osmpbf` was chosen over `osmpbfreader` by measurement on malta (docs/benchmarks.md).

use std::path::Path;

use osmpbf::{BlobDecode, BlobReader, Element, RelMemberType};
use rayon::prelude::*;

use super::{Collector, MemberType, OsmData, OsmError};

fn pbf_error(path: &Path, e: impl std::fmt::Display) -> OsmError {
    OsmError::Pbf {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

pub fn read_pbf(path: &Path) -> Result<OsmData, OsmError> {
    let file = std::fs::File::open(path).map_err(|source| OsmError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let blobs = BlobReader::new(std::io::BufReader::new(file));
    let collector = blobs
        .par_bridge()
        .map(|blob| -> Result<Collector, OsmError> {
            let blob = blob.map_err(|e| pbf_error(path, e))?;
            let mut c = Collector::new();
            match blob.decode().map_err(|e| pbf_error(path, e))? {
                BlobDecode::OsmData(block) => {
                    for element in block.elements() {
                        collect_element(&mut c, element, path)?;
                    }
                }
                BlobDecode::OsmHeader(header) => {
                    for feature in header.required_features() {
                        if !matches!(feature.as_str(), "OsmSchema-V0.6" | "DenseNodes") {
                            return Err(pbf_error(
                                path,
                                format!("unsupported required feature {feature}"),
                            ));
                        }
                    }
                }
                BlobDecode::Unknown(_) => {}
            }
            Ok(c)
        })
        .try_reduce(Collector::new, |a, b| Ok(a.merge(b)))?;
    Ok(collector.finish())
}

fn collect_element(c: &mut Collector, element: Element<'_>, path: &Path) -> Result<(), OsmError> {
    match element {
        Element::Node(n) => {
            let tags: Vec<(&str, &str)> = n.tags().collect();
            c.node(n.id(), n.lon(), n.lat(), &tags);
        }
        Element::DenseNode(n) => {
            let tags: Vec<(&str, &str)> = n.tags().collect();
            c.node(n.id(), n.lon(), n.lat(), &tags);
        }
        Element::Way(w) => {
            let tags: Vec<(&str, &str)> = w.tags().collect();
            c.way(w.id(), w.refs(), &tags);
        }
        Element::Relation(r) => {
            let tags: Vec<(&str, &str)> = r.tags().collect();
            if !tags.iter().any(|&(k, v)| k == "type" && v == "restriction") {
                c.relation(r.id(), &[], &tags);
                return Ok(());
            }
            let mut members = Vec::new();
            for m in r.members() {
                let role = m.role().map_err(|e| pbf_error(path, e))?;
                let ty = match m.member_type {
                    RelMemberType::Node => MemberType::Node,
                    RelMemberType::Way => MemberType::Way,
                    RelMemberType::Relation => MemberType::Relation,
                };
                members.push((ty, m.member_id, role));
            }
            c.relation(r.id(), &members, &tags);
        }
    }
    Ok(())
}
