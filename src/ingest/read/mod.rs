//! Reading a log: its bytes ([`bytes`]: mapped or read), and either a
//! workbook through calamine ([`excel`]) or a text log ([`text`]): the
//! bytes decoded ([`decode`]), the line filter ([`lines`]), the lexers
//! ([`lex`]), the dialect and its sniffer ([`dialect`]), each column's
//! decimal marks and digit groups ([`marks`]) and the fast scan of the
//! regular data region ([`fast`]). Each reader hands a
//! [`RawTable`](crate::ingest::table::RawTable) to the stages that follow.

mod bytes;
mod decode;
mod dialect;
pub mod excel;
mod fast;
mod lex;
mod lines;
mod marks;
mod text;

pub(crate) use bytes::read_file;
pub(crate) use text::read_text;
