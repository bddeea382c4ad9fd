//! A sequence of vectors of one dimension (a trajectory's states or controls) in one buffer.

use std::fmt;
use std::ops::{Index, IndexMut, Range};

use faer::{Col, ColRef};

/// `len` vectors of `dim` entries each, stored one after another in one buffer: x_t is
/// `series[t]`, a slice of `dim` entries (row t of a row-major `len × dim` array). One
/// allocation for a whole trajectory, where a `Vec<Col<f64>>` makes one per vector.
#[derive(Clone, Default, PartialEq)]
pub struct Series {
    dim: usize,
    /// `entries.len() / dim`, kept apart for vectors of no entries (a system without
    /// controls).
    len: usize,
    entries: Vec<f64>,
}

impl Series {
    /// No vectors yet, of `dim` entries each.
    pub fn new(dim: usize) -> Self {
        Self::with_capacity(dim, 0)
    }

    /// [`Series::new`] with room for `len` vectors.
    pub fn with_capacity(dim: usize, len: usize) -> Self {
        Self {
            dim,
            len: 0,
            entries: Vec::with_capacity(len * dim),
        }
    }

    /// The vectors of row-major `rows` (`dim` entries each; `rows.len()` a multiple of
    /// `dim`, which must be at least 1).
    pub fn from_rows(dim: usize, rows: &[f64]) -> Self {
        assert!(
            dim > 0 && rows.len().is_multiple_of(dim),
            "rows of {dim} entries"
        );
        Self {
            dim,
            len: rows.len() / dim,
            entries: rows.to_vec(),
        }
    }

    /// Entries per vector.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Number of vectors.
    pub fn len(&self) -> usize {
        self.len
    }

    /// True when it holds no vector.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Appends a vector of [`Series::dim`] entries.
    pub fn push(&mut self, x: &[f64]) {
        assert_eq!(x.len(), self.dim, "a vector of the series' dimension");
        self.entries.extend_from_slice(x);
        self.len += 1;
    }

    /// [`Series::push`] of a faer column (of any stride).
    pub fn push_col(&mut self, x: ColRef<'_, f64>) {
        assert_eq!(x.nrows(), self.dim, "a vector of the series' dimension");
        self.entries.extend((0..x.nrows()).map(|i| x[i]));
        self.len += 1;
    }

    /// Vector t, if t < len.
    pub fn get(&self, t: usize) -> Option<&[f64]> {
        (t < self.len).then(|| &self.entries[t * self.dim..][..self.dim])
    }

    /// The first vector.
    pub fn first(&self) -> Option<&[f64]> {
        self.get(0)
    }

    /// The last vector.
    pub fn last(&self) -> Option<&[f64]> {
        self.len.checked_sub(1).and_then(|t| self.get(t))
    }

    /// Vector t as a faer column view.
    ///
    /// # Panics
    /// When t ≥ len.
    pub fn col(&self, t: usize) -> ColRef<'_, f64> {
        ColRef::from_slice(&self[t])
    }

    /// Vector t copied into an owned column.
    ///
    /// # Panics
    /// When t ≥ len.
    pub fn to_col(&self, t: usize) -> Col<f64> {
        let x = &self[t];
        Col::from_fn(x.len(), |i| x[i])
    }

    /// The vectors in order.
    pub fn iter(&self) -> impl DoubleEndedIterator<Item = &[f64]> + ExactSizeIterator + Clone {
        let (dim, entries) = (self.dim, &self.entries[..]);
        (0..self.len).map(move |t| &entries[t * dim..][..dim])
    }

    /// The vectors in order, as faer column views.
    pub fn cols(&self) -> impl DoubleEndedIterator<Item = ColRef<'_, f64>> + ExactSizeIterator {
        self.iter().map(ColRef::from_slice)
    }

    /// The vectors in order, mutable.
    pub fn iter_mut(&mut self) -> impl Iterator<Item = &mut [f64]> {
        let (dim, len) = (self.dim, self.len);
        let mut rest = &mut self.entries[..];
        (0..len).map(move |_| {
            let (head, tail) = std::mem::take(&mut rest).split_at_mut(dim);
            rest = tail;
            head
        })
    }

    /// Keeps the first `len` vectors.
    pub fn truncate(&mut self, len: usize) {
        if len < self.len {
            self.entries.truncate(len * self.dim);
            self.len = len;
        }
    }

    /// Vectors `range` copied into a new series.
    ///
    /// # Panics
    /// When the range reaches past the end.
    pub fn slice(&self, range: Range<usize>) -> Series {
        assert!(
            range.start <= range.end && range.end <= self.len,
            "a range of the series"
        );
        Series {
            dim: self.dim,
            len: range.len(),
            entries: self.entries[range.start * self.dim..range.end * self.dim].to_vec(),
        }
    }
}

impl Index<usize> for Series {
    type Output = [f64];
    /// Vector t.
    ///
    /// # Panics
    /// When t ≥ len.
    fn index(&self, t: usize) -> &[f64] {
        match self.get(t) {
            Some(x) => x,
            None => panic!("vector {t} of a series of {}", self.len),
        }
    }
}

impl IndexMut<usize> for Series {
    fn index_mut(&mut self, t: usize) -> &mut [f64] {
        assert!(t < self.len, "vector {t} of a series of {}", self.len);
        let dim = self.dim;
        &mut self.entries[t * dim..][..dim]
    }
}

/// Columns of one dimension (that of the first; none: dimension 0).
///
/// # Panics
/// When the columns' dimensions differ.
impl FromIterator<Col<f64>> for Series {
    fn from_iter<I: IntoIterator<Item = Col<f64>>>(iter: I) -> Self {
        let mut iter = iter.into_iter().peekable();
        let dim = iter.peek().map_or(0, Col::nrows);
        let mut s = Series::with_capacity(dim, iter.size_hint().0);
        for x in iter {
            s.push_col(x.as_ref());
        }
        s
    }
}

impl From<Vec<Col<f64>>> for Series {
    /// [`Series::from_iter`] of the columns.
    fn from(cols: Vec<Col<f64>>) -> Self {
        cols.into_iter().collect()
    }
}

impl fmt::Debug for Series {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_list().entries(self.iter()).finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vectors_come_back_as_pushed() {
        for dim in [0, 1, 4, 8, 9, 13] {
            let mut s = Series::new(dim);
            for t in 0..5 {
                s.push(&(0..dim).map(|i| (10 * t + i) as f64).collect::<Vec<_>>());
            }
            assert_eq!(s.len(), 5);
            for (t, x) in s.iter().enumerate() {
                assert_eq!(
                    x,
                    &(0..dim).map(|i| (10 * t + i) as f64).collect::<Vec<_>>()[..]
                );
            }
            assert_eq!(s.iter_mut().count(), 5);
            if dim > 0 {
                let flat: Vec<f64> = s.iter().flatten().copied().collect();
                assert_eq!(Series::from_rows(dim, &flat), s);
            }
            let part = s.slice(1..4);
            assert_eq!(
                (part.len(), part.first(), part.last()),
                (3, s.get(1), s.get(3))
            );
            s.truncate(2);
            assert_eq!((s.len(), s.get(2)), (2, None));
        }
    }

    #[test]
    fn writes_stay_in_their_vector() {
        let mut s: Series = (0..3)
            .map(|t| Col::from_fn(3, |i| (t * 3 + i) as f64))
            .collect();
        s[1][2] = -1.0;
        for x in s.iter_mut() {
            x[0] += 100.0;
        }
        assert_eq!(&s[0], &[100.0, 1.0, 2.0]);
        assert_eq!(&s[1], &[103.0, 4.0, -1.0]);
        assert_eq!(&s[2], &[106.0, 7.0, 8.0]);
    }
}
