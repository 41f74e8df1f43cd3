//! Which files a report writes. `lean` (the default) keeps a report small
//! enough for a fleet: the numbers and one self-contained interactive page;
//! `full` adds every series and every static figure, as a paper needs.

crate::error::choice! {
    /// The set of files an analyze report (and each run of a batch) writes.
    #[derive(Default)]
    pub enum Outputs("report outputs") {
        /// `metrics.json` and `report.html` (interactive, self-contained),
        /// with the static figures a reader needs to see the run at a glance.
        #[default]
        Lean = "lean",
        /// Everything: the series (CSV), every figure as PNG and SVG, the
        /// page.
        Full = "full",
    }
}
