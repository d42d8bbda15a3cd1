//! A parameter's path into the scenario (`sensor.position_mm[0]`,
//! `controller.servo.prismatic_kp_n_m`): parsed into segments and written into the
//! scenario's TOML table, refused where the path names no key of the base scenario.

/// One segment of a parameter's path: a key or an array index.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum Segment {
    Key(String),
    Index(usize),
}

pub(super) fn parse_path(path: &str) -> Result<Vec<Segment>, String> {
    let mut segments = Vec::new();
    for part in path.split('.') {
        let (key, mut rest) = part.split_once('[').map_or((part, ""), |(k, r)| (k, r));
        let valid = !key.is_empty()
            && key
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
        if !valid {
            return Err(format!(
                "`{path}`: `{part}` is not a key; expected keys joined by `.`, each with an optional `[index]`"
            ));
        }
        segments.push(Segment::Key(key.to_string()));
        while !rest.is_empty() {
            let (index, after) = rest
                .split_once(']')
                .ok_or_else(|| format!("`{path}`: `[` without `]`"))?;
            let index = index.parse::<usize>().map_err(|_| {
                format!("`{path}`: `[{index}]` is not an index; expected [0], [1], …")
            })?;
            segments.push(Segment::Index(index));
            rest = after.strip_prefix('[').unwrap_or(after);
            if !after.is_empty() && !after.starts_with('[') {
                return Err(format!("`{path}`: `{after}` after an index"));
            }
        }
    }
    Ok(segments)
}

/// Sets `value` at `segments` in `table`, creating tables on the way; an index must
/// point into an array the base scenario has.
pub(super) fn set(
    table: &mut toml::Table,
    segments: &[Segment],
    value: toml::Value,
) -> Result<(), String> {
    let Some(Segment::Key(key)) = segments.first() else {
        return Err("a path begins with a key".into());
    };
    // An absent key, with the keys its table has (for a suggestion).
    let created =
        (!table.contains_key(key)).then(|| (key.clone(), table.keys().cloned().collect()));
    let slot = table
        .entry(key.clone())
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    set_in(slot, &segments[1..], value, created)
}

pub(super) fn set_in(
    slot: &mut toml::Value,
    rest: &[Segment],
    value: toml::Value,
    created: Option<(String, Vec<String>)>,
) -> Result<(), String> {
    match rest.first() {
        None => {
            // An integer key (a seed, an iteration count) takes an integer.
            *slot = match (&*slot, value) {
                (toml::Value::Integer(_), toml::Value::Float(v)) => {
                    toml::Value::Integer(v.round() as i64)
                }
                (_, value) => value,
            };
            Ok(())
        }
        Some(Segment::Key(_)) => {
            if !slot.is_table() {
                *slot = toml::Value::Table(toml::Table::new());
            }
            set(slot.as_table_mut().expect("a table"), rest, value)
        }
        Some(Segment::Index(i)) => {
            if let Some((key, siblings)) = created {
                let near = siblings
                    .iter()
                    .min_by_key(|s| strsim::damerau_levenshtein(&key, s))
                    .filter(|s| strsim::damerau_levenshtein(&key, s) <= 3)
                    .map_or(String::new(), |s| format!("; did you mean `{s}`?"));
                return Err(format!(
                    "`{key}` is not in the base scenario, and [{i}] needs an array there{near}"
                ));
            }
            let array = slot.as_array_mut().ok_or_else(|| {
                format!("[{i}] into a key of the base scenario that is not an array")
            })?;
            let n = array.len();
            let item = array
                .get_mut(*i)
                .ok_or_else(|| format!("[{i}] into an array of {n} in the base scenario"))?;
            set_in(item, &rest[1..], value, None)
        }
    }
}
