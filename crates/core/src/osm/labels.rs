//! The texts of a way that turn-by-turn steps read: name, ref, destination signs, lanes.

/// The texts of a way as read from OSM, before interning.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct WayLabels {
    pub name: Option<String>,
    pub reference: Option<String>,
    /// `name:<language>` values, sorted by language.
    pub names_by_language: Vec<(String, String)>,
    /// Index 0: in the way's node order; 1: against it.
    pub destination: [Option<String>; 2],
    pub destination_ref: [Option<String>; 2],
    pub turn_lanes: [Option<String>; 2],
}

impl WayLabels {
    /// Reads the label tags of a way. `tag` looks one key up.
    pub fn from_tags<'a>(tags: &[(&'a str, &'a str)]) -> Self {
        let tag = |key: &str| -> Option<String> {
            tags.iter()
                .find(|(k, _)| *k == key)
                .map(|(_, v)| v.trim())
                .filter(|v| !v.is_empty())
                .map(str::to_string)
        };
        let directed = |base: &str, forward_default: bool| -> [Option<String>; 2] {
            let plain = tag(base);
            let forward = tag(&format!("{base}:forward"));
            let backward = tag(&format!("{base}:backward"));
            [
                forward.or_else(|| plain.clone().filter(|_| forward_default)),
                backward.or(plain.filter(|_| !forward_default)),
            ]
        };
        let mut names_by_language: Vec<(String, String)> = tags
            .iter()
            .filter_map(|(k, v)| {
                let lang = k.strip_prefix("name:")?;
                let plausible = !lang.is_empty()
                    && lang.len() <= 8
                    && lang.bytes().all(|b| b.is_ascii_alphabetic() || b == b'-');
                (plausible && !v.trim().is_empty())
                    .then(|| (lang.to_string(), v.trim().to_string()))
            })
            .collect();
        names_by_language.sort();
        names_by_language.dedup_by(|a, b| a.0 == b.0);
        // Signs without a direction apply to both ways (OSRM's car profile); lanes
        // without one describe the way's own direction only.
        let both = |base: &str| -> [Option<String>; 2] {
            let plain = tag(base);
            [
                tag(&format!("{base}:forward")).or_else(|| plain.clone()),
                tag(&format!("{base}:backward")).or(plain),
            ]
        };
        WayLabels {
            name: tag("name"),
            reference: tag("ref"),
            names_by_language,
            destination: both("destination"),
            destination_ref: both("destination:ref"),
            turn_lanes: directed("turn:lanes", true),
        }
    }

    pub fn is_empty(&self) -> bool {
        *self == WayLabels::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_read_directions_and_languages() {
        let tags = [
            ("name", "Triq il-Kbira"),
            ("name:en", "Main Street"),
            ("name:mt", "Triq il-Kbira"),
            ("name:", "junk"),
            ("ref", "A1"),
            ("destination:forward", "Valletta"),
            ("destination:backward", "Mdina"),
            ("destination:ref", "A2"),
            ("turn:lanes", "left|through"),
        ];
        let w = WayLabels::from_tags(&tags);
        assert_eq!(w.name.as_deref(), Some("Triq il-Kbira"));
        assert_eq!(w.names_by_language.len(), 2);
        assert_eq!(w.destination[0].as_deref(), Some("Valletta"));
        assert_eq!(w.destination[1].as_deref(), Some("Mdina"));
        assert_eq!(w.destination_ref[1].as_deref(), Some("A2"));
        assert_eq!(w.turn_lanes, [Some("left|through".into()), None]);
        assert!(WayLabels::from_tags(&[("highway", "primary")]).is_empty());
    }
}
