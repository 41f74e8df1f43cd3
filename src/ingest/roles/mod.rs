//! Roles: what each column of the table holds. Header names are matched
//! ([`names`]), every column is given a role ([`assign`](mod@assign): by the kind of
//! its cells, its name, the evidence in a headerless log's data
//! ([`evidence`]), or as given), its numbers are taken out of the table
//! ([`extract`](mod@extract)), and a log whose rows are tagged by sensor is found and
//! pivoted ([`tagged`]). The role vocabulary itself is in
//! [`spec`](crate::ingest::spec).

mod assign;
mod evidence;
mod extract;
mod names;
pub(crate) mod tagged;

pub(crate) use assign::assign;
pub(crate) use extract::extract;
pub(crate) use names::{names_a_column, unit_hint};
