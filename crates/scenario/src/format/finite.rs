//! Every non-finite number of a scenario, found by walking its serialized form, with the dotted
//! path a user would write in `--set` (the spelling of [`super::Check`]): struct fields `a.b`,
//! list entries `a[k]`, tuple (and 2D vector) entries `a.0`; enum variants and `Some` are
//! transparent, as in `--set` paths. [`super::Scenario::validate`] refuses each one, so no field
//! can carry a NaN or an infinity past validation whether or not its case checks it.

use serde::ser::{self, Serialize};
use std::fmt::Write;

/// `(path, value)` of every NaN or infinite `f64` (and `f32`) in `value`, in serialization order.
pub(crate) fn non_finite<T: Serialize + ?Sized>(value: &T) -> Vec<(String, f64)> {
    let mut w = Walker::default();
    // the walker itself never fails; a type whose `Serialize` fails is walked up to there
    let _ = value.serialize(&mut w);
    w.found
}

#[derive(Default)]
struct Walker {
    path: String,
    found: Vec<(String, f64)>,
}

/// One step down the tree.
enum Seg<'a> {
    /// A struct field: `.name`.
    Field(&'a str),
    /// A list entry: `[k]`.
    Index(usize),
    /// A tuple entry: `.k`.
    Tuple(usize),
}

impl Walker {
    fn number(&mut self, v: f64) {
        if !v.is_finite() {
            self.found.push((self.path.clone(), v));
        }
    }

    fn child<T: Serialize + ?Sized>(&mut self, seg: Seg, v: &T) -> Result<(), Error> {
        let len = self.path.len();
        let dot = if self.path.is_empty() { "" } else { "." };
        let _ = match seg {
            Seg::Field(name) => write!(self.path, "{dot}{name}"),
            Seg::Index(k) => write!(self.path, "[{k}]"),
            Seg::Tuple(k) => write!(self.path, "{dot}{k}"),
        };
        let r = v.serialize(&mut *self);
        self.path.truncate(len);
        r
    }
}

type Error = serde_json::Error;

/// A compound value (list, tuple, struct, map) being walked: its entries so far.
struct Compound<'a> {
    w: &'a mut Walker,
    k: usize,
}

impl Compound<'_> {
    fn next<T: Serialize + ?Sized>(&mut self, tuple: bool, v: &T) -> Result<(), Error> {
        let k = self.k;
        self.k += 1;
        let seg = if tuple { Seg::Tuple(k) } else { Seg::Index(k) };
        self.w.child(seg, v)
    }
}

macro_rules! ignore {
    ($($name:ident: $ty:ty),* $(,)?) => {
        $(fn $name(self, _: $ty) -> Result<(), Error> { Ok(()) })*
    };
}

impl<'a> ser::Serializer for &'a mut Walker {
    type Ok = ();
    type Error = Error;
    type SerializeSeq = Compound<'a>;
    type SerializeTuple = Compound<'a>;
    type SerializeTupleStruct = Compound<'a>;
    type SerializeTupleVariant = Compound<'a>;
    type SerializeMap = Compound<'a>;
    type SerializeStruct = Compound<'a>;
    type SerializeStructVariant = Compound<'a>;

    ignore!(
        serialize_bool: bool,
        serialize_i8: i8,
        serialize_i16: i16,
        serialize_i32: i32,
        serialize_i64: i64,
        serialize_u8: u8,
        serialize_u16: u16,
        serialize_u32: u32,
        serialize_u64: u64,
        serialize_char: char,
        serialize_str: &str,
        serialize_bytes: &[u8],
        serialize_unit_struct: &'static str,
    );

    fn serialize_f32(self, v: f32) -> Result<(), Error> {
        self.number(v as f64);
        Ok(())
    }
    fn serialize_f64(self, v: f64) -> Result<(), Error> {
        self.number(v);
        Ok(())
    }
    fn serialize_none(self) -> Result<(), Error> {
        Ok(())
    }
    fn serialize_some<T: Serialize + ?Sized>(self, v: &T) -> Result<(), Error> {
        v.serialize(self)
    }
    fn serialize_unit(self) -> Result<(), Error> {
        Ok(())
    }
    fn serialize_unit_variant(self, _: &'static str, _: u32, _: &'static str) -> Result<(), Error> {
        Ok(())
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        v: &T,
    ) -> Result<(), Error> {
        v.serialize(self)
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        v: &T,
    ) -> Result<(), Error> {
        v.serialize(self)
    }
    fn serialize_seq(self, _: Option<usize>) -> Result<Compound<'a>, Error> {
        Ok(Compound { w: self, k: 0 })
    }
    fn serialize_tuple(self, _: usize) -> Result<Compound<'a>, Error> {
        Ok(Compound { w: self, k: 0 })
    }
    fn serialize_tuple_struct(self, _: &'static str, _: usize) -> Result<Compound<'a>, Error> {
        Ok(Compound { w: self, k: 0 })
    }
    fn serialize_tuple_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Compound<'a>, Error> {
        Ok(Compound { w: self, k: 0 })
    }
    fn serialize_map(self, _: Option<usize>) -> Result<Compound<'a>, Error> {
        Ok(Compound { w: self, k: 0 })
    }
    fn serialize_struct(self, _: &'static str, _: usize) -> Result<Compound<'a>, Error> {
        Ok(Compound { w: self, k: 0 })
    }
    fn serialize_struct_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Compound<'a>, Error> {
        Ok(Compound { w: self, k: 0 })
    }
}

impl ser::SerializeSeq for Compound<'_> {
    type Ok = ();
    type Error = Error;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), Error> {
        self.next(false, v)
    }
    fn end(self) -> Result<(), Error> {
        Ok(())
    }
}

impl ser::SerializeTuple for Compound<'_> {
    type Ok = ();
    type Error = Error;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), Error> {
        self.next(true, v)
    }
    fn end(self) -> Result<(), Error> {
        Ok(())
    }
}

impl ser::SerializeTupleStruct for Compound<'_> {
    type Ok = ();
    type Error = Error;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), Error> {
        self.next(true, v)
    }
    fn end(self) -> Result<(), Error> {
        Ok(())
    }
}

impl ser::SerializeTupleVariant for Compound<'_> {
    type Ok = ();
    type Error = Error;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), Error> {
        self.next(true, v)
    }
    fn end(self) -> Result<(), Error> {
        Ok(())
    }
}

/// The scenario has no maps; a map's values are walked as `[k]`, k counting its entries.
impl ser::SerializeMap for Compound<'_> {
    type Ok = ();
    type Error = Error;
    fn serialize_key<T: Serialize + ?Sized>(&mut self, _: &T) -> Result<(), Error> {
        Ok(())
    }
    fn serialize_value<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), Error> {
        self.next(false, v)
    }
    fn end(self) -> Result<(), Error> {
        Ok(())
    }
}

impl ser::SerializeStruct for Compound<'_> {
    type Ok = ();
    type Error = Error;
    fn serialize_field<T: Serialize + ?Sized>(
        &mut self,
        name: &'static str,
        v: &T,
    ) -> Result<(), Error> {
        self.w.child(Seg::Field(name), v)
    }
    fn end(self) -> Result<(), Error> {
        Ok(())
    }
}

impl ser::SerializeStructVariant for Compound<'_> {
    type Ok = ();
    type Error = Error;
    fn serialize_field<T: Serialize + ?Sized>(
        &mut self,
        name: &'static str,
        v: &T,
    ) -> Result<(), Error> {
        self.w.child(Seg::Field(name), v)
    }
    fn end(self) -> Result<(), Error> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::non_finite;
    use serde::Serialize;

    #[derive(Serialize)]
    struct Inner {
        x: f64,
        pair: (f64, f64),
    }

    #[derive(Serialize)]
    enum Wrap {
        Case(Inner),
        Given { t: f64 },
    }

    #[derive(Serialize)]
    struct Outer {
        list: Vec<f64>,
        opt: Option<f64>,
        setup: Wrap,
        other: Wrap,
        pairs: Vec<(f64, f64)>,
    }

    #[test]
    fn paths_are_spelled_as_the_checks_spell_them() {
        let v = Outer {
            list: vec![1.0, f64::NAN],
            opt: Some(f64::INFINITY),
            setup: Wrap::Case(Inner {
                x: f64::NEG_INFINITY,
                pair: (0.0, f64::NAN),
            }),
            other: Wrap::Given { t: f64::NAN },
            pairs: vec![(1.0, 2.0), (f64::INFINITY, 1.0)],
        };
        let found: Vec<String> = non_finite(&v).into_iter().map(|p| p.0).collect();
        assert_eq!(
            found,
            [
                "list[1]",
                "opt",
                "setup.x",
                "setup.pair.1",
                "other.t",
                "pairs[1].0"
            ]
        );
        let ok = Outer {
            list: vec![],
            opt: None,
            setup: Wrap::Given { t: 1.0 },
            other: Wrap::Given { t: 2.0 },
            pairs: vec![],
        };
        assert!(non_finite(&ok).is_empty());
    }
}
