//! Charging stations in an extract: `amenity=charging_station` nodes, and closed or open
//! ways (a mapped forecourt or car park) whose centroid stands for the station.
//!
//! What is kept per station: `name`, `operator`, `capacity` (cars at once), the sockets
//! (`socket:<type>=<count>`) and the most power any socket gives (`socket:<type>:output`,
//! or `charging_station:output`), parsed into kW.

use super::profile::{Tags, tag};

/// What the tags say about a station.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StationTags {
    pub name: String,
    pub operator: String,
    /// `type2:2,ccs:1`: each `socket:<type>` with its count (`yes` and unparsed counts
    /// are kept as written), sorted by type.
    pub sockets: String,
    /// The most any socket gives, kW; `None` when no output is tagged or none parses.
    pub power_kw: Option<f64>,
    /// Cars that can charge at once; 0 when not tagged.
    pub capacity: u32,
}

/// Where a station was mapped.
#[derive(Debug, Clone, PartialEq)]
pub enum StationPlace {
    Node([f64; 2]),
    /// Node references of the way, resolved to a centroid once every node is read.
    Way(Vec<i64>),
}

#[derive(Debug, Clone, PartialEq)]
pub struct OsmStation {
    /// `node/<id>` or `way/<id>`.
    pub id: String,
    pub place: StationPlace,
    pub tags: StationTags,
}

pub fn is_charging_station(tags: &Tags<'_>) -> bool {
    tag(tags, "amenity") == Some("charging_station")
}

/// Reads the station's tags.
pub fn station_tags(tags: &Tags<'_>) -> StationTags {
    let text = |key| tag(tags, key).unwrap_or("").trim().to_string();
    let mut sockets: Vec<(String, String)> = Vec::new();
    let mut power_kw: Option<f64> = None;
    let mut bump = |p: Option<f64>| {
        if let Some(p) = p {
            power_kw = Some(power_kw.map_or(p, |q: f64| q.max(p)));
        }
    };
    for &(k, v) in tags {
        let Some(rest) = k.strip_prefix("socket:") else {
            if k == "charging_station:output" {
                bump(parse_power_kw(v));
            }
            continue;
        };
        match rest.split_once(':') {
            Some((_, "output")) => bump(parse_power_kw(v)),
            Some(_) => {}
            None if v.trim() != "no" && v.trim() != "0" => {
                sockets.push((rest.to_string(), v.trim().to_string()));
            }
            None => {}
        }
    }
    sockets.sort();
    StationTags {
        name: text("name"),
        operator: text("operator"),
        sockets: sockets
            .iter()
            .map(|(t, n)| format!("{t}:{n}"))
            .collect::<Vec<_>>()
            .join(","),
        power_kw,
        capacity: tag(tags, "capacity")
            .and_then(|c| c.trim().parse().ok())
            .unwrap_or(0),
    }
}

/// The most power an output value names, in kW: `50 kW`, `22kW`, `7.4`, `11000 W`,
/// `3.7 kW;22 kW`, `50 kVA` (taken as kW). `None` when nothing parses or it is not a
/// plausible charger (over 1 MW, or not positive).
pub fn parse_power_kw(value: &str) -> Option<f64> {
    value
        .split([';', ','])
        .filter_map(|part| {
            let part = part.trim().to_ascii_lowercase();
            let digits_end = part
                .find(|c: char| !(c.is_ascii_digit() || c == '.'))
                .unwrap_or(part.len());
            let number: f64 = part[..digits_end].parse().ok()?;
            let unit = part[digits_end..].trim();
            let kw = match unit {
                "" | "kw" | "kva" => number,
                "w" => number / 1000.0,
                "mw" => number * 1000.0,
                _ => return None,
            };
            (kw > 0.0 && kw <= 1000.0).then_some(kw)
        })
        .reduce(f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outputs_parse_into_kilowatts() {
        assert_eq!(parse_power_kw("50 kW"), Some(50.0));
        assert_eq!(parse_power_kw("22kW"), Some(22.0));
        assert_eq!(parse_power_kw("7.4"), Some(7.4));
        assert_eq!(parse_power_kw("11000 W"), Some(11.0));
        assert_eq!(parse_power_kw("3.7 kW;22 kW"), Some(22.0));
        assert_eq!(parse_power_kw("fast"), None);
        assert_eq!(parse_power_kw("0"), None);
    }

    #[test]
    fn tags_give_sockets_power_and_capacity() {
        let tags = [
            ("amenity", "charging_station"),
            ("name", " Park & Charge "),
            ("operator", "ARMS"),
            ("capacity", "4"),
            ("socket:type2", "2"),
            ("socket:type2:output", "22 kW"),
            ("socket:type2_combo", "1"),
            ("socket:type2_combo:output", "50 kW"),
            ("socket:schuko", "no"),
        ];
        assert!(is_charging_station(&tags));
        let t = station_tags(&tags);
        assert_eq!(t.name, "Park & Charge");
        assert_eq!(t.operator, "ARMS");
        assert_eq!(t.capacity, 4);
        assert_eq!(t.sockets, "type2:2,type2_combo:1");
        assert_eq!(t.power_kw, Some(50.0));
    }
}
