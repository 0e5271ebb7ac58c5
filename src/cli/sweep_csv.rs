//! The sweep's CSV: one row per flight, numbers at full precision (shortest round-trip), so
//! two runs of the same flights compare exactly; and `--merge` of shard files.

use super::sweep_plan::Flight;
use anyhow::{bail, ensure, Context, Result};
use morphoplan::sim::metrics::Metrics;
use std::collections::HashMap;
use std::path::PathBuf;

/// The columns, in order; the last two (solve times) are wall clock and differ between runs
/// of the same flights, every other column is deterministic.
pub const HEADER: [&str; 25] = [
    "flight",
    "scenario",
    "seed",
    "settings",
    "success",
    "reached_goal",
    "collided",
    "contact_t_s",
    "contact_part",
    "contact_obstacle",
    "contact_depth_m",
    "min_clearance_m",
    "min_planned_clearance_m",
    "min_planned_seen_clearance_m",
    "mean_deviation_m",
    "max_deviation_m",
    "time_to_goal_s",
    "max_joint_angle_rad",
    "cycles",
    "sqp_iterations_mean",
    "planner_failures",
    "guard_active_s",
    "expect_met",
    "solve_p50_ms",
    "solve_p99_ms",
];

/// A finite number at full precision, else empty.
fn num(v: f64) -> String {
    if v.is_finite() {
        format!("{v}")
    } else {
        String::new()
    }
}

fn opt(v: Option<f64>) -> String {
    v.map_or(String::new(), num)
}

/// The first contact as (t_s, part, obstacle, depth_m), empty when there was none.
fn contact(m: &Metrics) -> [String; 4] {
    m.first_contact.as_ref().map_or(Default::default(), |c| {
        [
            num(c.t_s),
            c.part.clone(),
            c.obstacle.to_string(),
            num(c.depth_m),
        ]
    })
}

/// One flight's row.
pub fn row(f: &Flight, settings: &str, m: &Metrics) -> Vec<String> {
    let [ct, cp, co, cd] = contact(m);
    let p = &m.planner;
    vec![
        f.index.to_string(),
        m.scenario.clone(),
        f.seed.to_string(),
        settings.to_string(),
        m.success.to_string(),
        m.reached_goal.to_string(),
        m.collided.to_string(),
        ct,
        cp,
        co,
        cd,
        num(m.min_clearance_m),
        opt(m.min_planned_clearance_m),
        opt(m.min_planned_seen_clearance_m),
        num(m.mean_deviation_m),
        num(m.max_deviation_m),
        opt(m.time_to_goal_s),
        num(m.max_joint_angle_rad),
        p.cycles.to_string(),
        num(p.sqp_iterations_mean),
        p.failures.to_string(),
        num(m.guard_active_s),
        m.expect_met.to_string(),
        num(p.solve_ms_p50),
        num(p.solve_ms_p99),
    ]
}

/// A field quoted when it holds a comma, a quote or a line break (RFC 4180).
fn field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// The header and the rows as CSV text.
pub fn to_csv(rows: &[Vec<String>]) -> String {
    let line = |r: &[String]| r.iter().map(|f| field(f)).collect::<Vec<_>>().join(",") + "\n";
    let header: Vec<String> = HEADER.iter().map(|h| h.to_string()).collect();
    std::iter::once(&header)
        .chain(rows)
        .map(|r| line(r))
        .collect()
}

/// Splits CSV text into records of fields; `None` on an unterminated quote.
fn records(text: &str) -> Option<Vec<Vec<String>>> {
    let (mut out, mut rec, mut cur) = (Vec::new(), Vec::new(), String::new());
    let mut chars = text.chars().peekable();
    let mut quoted = false;
    while let Some(c) = chars.next() {
        match (quoted, c) {
            (true, '"') if chars.peek() == Some(&'"') => {
                chars.next();
                cur.push('"');
            }
            (true, '"') => quoted = false,
            (true, c) => cur.push(c),
            (false, '"') if cur.is_empty() => quoted = true,
            (false, ',') => rec.push(std::mem::take(&mut cur)),
            (false, '\r') => {}
            (false, '\n') => {
                rec.push(std::mem::take(&mut cur));
                out.push(std::mem::take(&mut rec));
            }
            (false, c) => cur.push(c),
        }
    }
    if quoted {
        return None;
    }
    if !cur.is_empty() || !rec.is_empty() {
        rec.push(cur);
        out.push(rec);
    }
    Some(out)
}

/// Joins shard files into one table in plan order (by `flight`), refusing files with another
/// header, malformed rows, and flights that appear twice.
pub fn merge(files: &[PathBuf]) -> Result<String> {
    ensure!(!files.is_empty(), "--merge: no files given");
    let mut rows: Vec<(usize, Vec<String>)> = Vec::new();
    let mut seen: HashMap<(String, String, String), PathBuf> = HashMap::new();
    for file in files {
        let name = file.display();
        let text = std::fs::read_to_string(file).with_context(|| format!("{name}: cannot read"))?;
        let mut recs = records(&text)
            .with_context(|| format!("{name}: unterminated quoted field"))?
            .into_iter();
        let header = recs.next().unwrap_or_default();
        if header != HEADER {
            bail!(
                "{name}: header {:?} is not a sweep header (expected {:?})",
                header.join(","),
                HEADER.join(",")
            );
        }
        for (line, r) in recs.enumerate() {
            ensure!(
                r.len() == HEADER.len(),
                "{name}: row {} has {} fields, the header {}",
                line + 2,
                r.len(),
                HEADER.len()
            );
            let flight: usize = r[0]
                .parse()
                .with_context(|| format!("{name}: row {}: flight {:?}", line + 2, r[0]))?;
            let key = (r[1].clone(), r[2].clone(), r[3].clone());
            if let Some(other) = seen.insert(key.clone(), file.clone()) {
                bail!(
                    "{name}: scenario {} seed {} settings {:?} is also in {} (shards overlap)",
                    key.0,
                    key.1,
                    key.2,
                    other.display()
                );
            }
            rows.push((flight, r));
        }
    }
    rows.sort_by_key(|(i, _)| *i);
    Ok(to_csv(
        &rows.into_iter().map(|(_, r)| r).collect::<Vec<_>>(),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_with_commas_and_quotes_round_trip() {
        let r = vec![vec![
            "1".into(),
            "a,b".into(),
            "say \"hi\"".into(),
            String::new(),
        ]];
        let text = to_csv(&r);
        let back = records(&text).unwrap();
        assert_eq!(back[1], r[0]);
        assert_eq!(back[0].len(), HEADER.len());
        assert!(records("a,\"open\n").is_none());
    }

    #[test]
    fn rows_carry_every_column_and_leave_unknowns_empty() {
        let f = Flight {
            index: 3,
            scenario: 0,
            setting: 0,
            seed: 9,
        };
        let m = Metrics {
            scenario: "s".into(),
            min_clearance_m: f64::INFINITY,
            mean_deviation_m: 0.125,
            min_planned_seen_clearance_m: Some(0.0625),
            first_contact: Some(morphoplan::sim::metrics::Contact {
                t_s: 4.5,
                p_ne_m: [1.0, 2.0],
                yaw_rad: 0.0,
                joint_rad: 1.5,
                obstacle: 2,
                part: "prop 3".into(),
                depth_m: 0.01,
            }),
            ..Metrics::default()
        };
        let r = row(&f, "sim.x=[1,2]", &m);
        assert_eq!(r.len(), HEADER.len());
        assert_eq!((r[0].as_str(), r[2].as_str()), ("3", "9"));
        assert_eq!(r[11], "", "no obstacle: no clearance");
        assert_eq!(r[7..11], ["4.5", "prop 3", "2", "0.01"]);
        assert_eq!(r[12], "", "no plan: no planned clearance");
        assert_eq!(r[13], "0.0625");
        assert_eq!(r[14], "0.125");
        assert!(to_csv(&[r]).contains(",\"sim.x=[1,2]\","));
    }
}
