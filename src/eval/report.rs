//! Reports: a Markdown table and the JSON contract.

use super::run::ResultRow;
use std::fmt::Write as _;

/// A finished evaluation.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Report {
    /// Protocol name.
    pub dataset: String,
    /// Number of folds.
    pub folds: usize,
    /// Rows.
    pub results: Vec<ResultRow>,
    /// Wall time, seconds.
    pub seconds: f64,
}

impl Report {
    /// Markdown: one table, rows = configurations, with per-part AP columns when
    /// several parts were run (and their mean), then the full metrics of `whole`
    /// (and of `fused`, the candidates protocols' fused ranking).
    pub fn markdown(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "### {} ({} folds, {:.1} s)\n",
            self.dataset, self.folds, self.seconds
        );
        let mut parts: Vec<String> = Vec::new();
        for r in &self.results {
            if !parts.contains(&r.part) {
                parts.push(r.part.clone());
            }
        }
        let mut labels: Vec<String> = Vec::new();
        for r in &self.results {
            if !labels.contains(&r.label) {
                labels.push(r.label.clone());
            }
        }
        if parts.len() > 1 {
            let _ = writeln!(s, "AP per part:\n");
            let _ = writeln!(s, "| configuration | {} | mean |", parts.join(" | "));
            let _ = writeln!(s, "|---|{}---|", "---|".repeat(parts.len()));
            for l in &labels {
                let vals: Vec<Option<f64>> = parts
                    .iter()
                    .map(|p| {
                        self.results
                            .iter()
                            .find(|r| &r.label == l && &r.part == p)
                            .map(|r| r.ap)
                    })
                    .collect();
                let got: Vec<f64> = vals.iter().flatten().copied().collect();
                let mean = if got.is_empty() {
                    f64::NAN
                } else {
                    got.iter().sum::<f64>() / got.len() as f64
                };
                let cells: Vec<String> = vals
                    .iter()
                    .map(|v| v.map(|x| format!("{x:.3}")).unwrap_or("-".into()))
                    .collect();
                let _ = writeln!(s, "| {l} | {} | {mean:.3} |", cells.join(" | "));
            }
            let _ = writeln!(s);
        }
        let cand = self.results.iter().any(|r| r.agreement.is_some());
        let _ = write!(
            s,
            "| configuration | part | AP | RR | R@1 | R@5 | R@10 | median rank | queries | relevant/query |"
        );
        if cand {
            let _ = write!(s, " agreement | candidates/take | query ms |");
        }
        let _ = writeln!(s);
        let _ = writeln!(
            s,
            "|---|---|---|---|---|---|---|---|---|---|{}",
            if cand { "---|---|---|" } else { "" }
        );
        for r in &self.results {
            if parts.len() > 1 && r.part != "whole" && r.part != super::candidates::FUSED_PART {
                continue;
            }
            let _ = write!(
                s,
                "| {} | {} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {} | {} | {:.1} |",
                r.label,
                r.part,
                r.ap,
                r.rr,
                r.r_at_1,
                r.r_at_5,
                r.r_at_10,
                r.median_rank,
                r.queries,
                r.relevant_per_query
            );
            if cand {
                let _ = write!(
                    s,
                    " {:.3} | {:.0} | {:.2} |",
                    r.agreement.unwrap_or(f64::NAN),
                    r.candidates_per_take.unwrap_or(f64::NAN),
                    r.query_ms.unwrap_or(f64::NAN)
                );
            }
            let _ = writeln!(s);
        }
        for r in self.results.iter().filter(|r| !r.worst.is_empty()) {
            let worst: Vec<String> = r
                .worst
                .iter()
                .map(|q| format!("`{}` {:.3}", q.query, q.ap))
                .collect();
            let _ = write!(
                s,
                "\nWorst {} queries, {}: {}",
                worst.len(),
                r.label,
                worst.join(", ")
            );
            if let Some(n) = r.cross_collection_queries {
                let _ = write!(s, " ({n} of {} queries span 2+ collections)", r.queries);
            }
            let _ = writeln!(s);
        }
        if self.dataset == "bandai-content" {
            for r in self.results.iter().filter(|r| r.part == "whole") {
                let _ = writeln!(s, "\nAP per content, {}:\n", r.label);
                let _ = writeln!(s, "| query | AP |\n|---|---|");
                for (q, ap) in &r.per_query_ap {
                    let _ = writeln!(s, "| {q} | {ap:.3} |");
                }
            }
        }
        s
    }
}
