//! CSV tables whose rows are serde structs: the header is the struct's field names (in
//! order), each row one `serialize` through the `csv` crate (quoting only where a field
//! needs it), and numbers in dad's text form, [`Num`]: the shortest text that reads back to
//! the same f64 (Rust's `{}`), `NaN` for unknown values. The `csv` crate's own float text
//! differs (`1e-7` for `0.0000001`), so float fields are [`Num`] or [`Fixed`].

use std::fmt;

use serde::{Serialize, Serializer};

/// An f64 written as Rust's `{}` (shortest round-trip, never an exponent), `NaN` when NaN.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Num(pub f64);

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.0.is_nan() {
            f.write_str("NaN")
        } else {
            write!(f, "{}", self.0)
        }
    }
}

impl Serialize for Num {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

/// [`Num`]'s text of `v`.
pub fn num(v: f64) -> String {
    Num(v).to_string()
}

/// `#[serde(serialize_with = "crate::table::as_num")]` on an f64 field: written as [`Num`].
///
/// # Errors
/// The serializer's.
pub fn as_num<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
    Num(*v).serialize(s)
}

/// An f64 written with `D` decimals (`{:.D}`), e.g. wall-clock seconds.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Fixed<const D: usize>(pub f64);

impl<const D: usize> Serialize for Fixed<D> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(&format_args!("{:.*}", D, self.0))
    }
}

/// The CSV text of `rows`: the header line, then one line per row, `\n`-terminated. With no
/// rows, the header alone (taken from `R::default()`).
pub fn csv<R: Serialize + Default>(rows: impl IntoIterator<Item = R>) -> String {
    let mut out = csv::Writer::from_writer(Vec::new());
    let mut any = false;
    for row in rows {
        any = true;
        // Writing into memory fails only on a row serde cannot express as CSV (a map, a
        // nested sequence), which the row types here do not have.
        let _ = out.serialize(row);
    }
    let bytes = out.into_inner().unwrap_or_default();
    let text = String::from_utf8(bytes).unwrap_or_default();
    if any {
        return text;
    }
    let mut header = csv::Writer::from_writer(Vec::new());
    let _ = header.serialize(R::default());
    let bytes = header.into_inner().unwrap_or_default();
    let full = String::from_utf8(bytes).unwrap_or_default();
    full.lines()
        .next()
        .map(|h| format!("{h}\n"))
        .unwrap_or_default()
}

/// The CSV text of `rows` whose first columns vary with the table (a sweep's grid keys):
/// the header is `lead` then `R`'s field names, and each row its lead cells (one per name
/// in `lead`) then the row.
pub fn csv_led<R: Serialize + Default>(
    lead: &[String],
    rows: impl IntoIterator<Item = (Vec<String>, R)>,
) -> String {
    let header = csv(Vec::<R>::new());
    let mut out = csv::WriterBuilder::new()
        .has_headers(false)
        .from_writer(Vec::new());
    let names = lead
        .iter()
        .map(String::as_str)
        .chain(header.trim_end().split(','));
    let _ = out.write_record(names);
    for (cells, row) in rows {
        for cell in &cells {
            let _ = out.write_field(cell);
        }
        // As in [`csv`]: a row of scalars always serialises.
        let _ = out.serialize(row);
    }
    let bytes = out.into_inner().unwrap_or_default();
    String::from_utf8(bytes).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Serialize, Default)]
    struct Row {
        name: String,
        n: usize,
        x: Num,
        seconds: Fixed<3>,
    }

    #[test]
    fn rows_are_a_header_and_one_line_each_with_numbers_as_rust_prints_them() {
        let rows = [
            Row {
                name: "a".into(),
                n: 1,
                x: Num(1e-7),
                seconds: Fixed(0.12345),
            },
            Row {
                name: "b, c".into(),
                n: 2,
                x: Num(f64::NAN),
                seconds: Fixed(2.0),
            },
        ];
        assert_eq!(
            csv(rows),
            "name,n,x,seconds\na,1,0.0000001,0.123\n\"b, c\",2,NaN,2.000\n"
        );
        assert_eq!(csv(Vec::<Row>::new()), "name,n,x,seconds\n");
        assert_eq!(Num(0.1 + 0.2).to_string(), "0.30000000000000004");
        assert_eq!(Num(-0.0).to_string(), "-0");
        assert_eq!(Num(f64::INFINITY).to_string(), "inf");
    }

    #[test]
    fn led_rows_start_with_their_own_cells_quoted_where_needed() {
        let row = |n| Row {
            name: "m".into(),
            n,
            x: Num(0.5),
            seconds: Fixed(1.0),
        };
        let lead = ["task.r".to_string(), "dad.iterations".to_string()];
        let rows = [
            (vec!["[1, 2]".to_string(), "5".to_string()], row(1)),
            (vec!["a\"b".to_string(), "10".to_string()], row(2)),
        ];
        assert_eq!(
            csv_led(&lead, rows),
            "task.r,dad.iterations,name,n,x,seconds\n\"[1, 2]\",5,m,1,0.5,1.000\n\"a\"\"b\",10,m,2,0.5,1.000\n"
        );
        assert_eq!(
            csv_led(&[], Vec::<(Vec<String>, Row)>::new()),
            "name,n,x,seconds\n"
        );
    }
}
