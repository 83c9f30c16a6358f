//! MATLAB level-5 MAT files (v6 and v7: plain and zlib-compressed elements),
//! read for the subset a measurement needs: real numeric matrices and their
//! names (MATLAB 5.0 MAT-File Format, The MathWorks 2019).
//!
//! Every size the file declares is checked against the bytes there are and
//! against the caller's limits before anything is allocated or inflated: a
//! matrix whose dimensions do not match its data, a negative or overflowing
//! dimension, an element longer than the file, a compressed element that
//! inflates past the limit (a decompression bomb: the inflate is streamed
//! and stopped at the cap) or one nested inside another (MATLAB writes one
//! level; 10 000 nested levels would otherwise recurse) are one line each.

use std::io::Read;

/// Compressed elements allowed inside one another (MATLAB writes none inside
/// a compressed element; one more level is accepted).
pub const MAX_NESTING: usize = 2;

/// Numeric classes (mxDOUBLE_CLASS … mxUINT64_CLASS).
const NUMERIC_CLASSES: std::ops::RangeInclusive<u32> = 6..=15;

const MI_INT8: u32 = 1;
const MI_UINT8: u32 = 2;
const MI_INT16: u32 = 3;
const MI_UINT16: u32 = 4;
const MI_INT32: u32 = 5;
const MI_UINT32: u32 = 6;
const MI_SINGLE: u32 = 7;
const MI_DOUBLE: u32 = 9;
const MI_INT64: u32 = 12;
const MI_UINT64: u32 = 13;
const MI_MATRIX: u32 = 14;
const MI_COMPRESSED: u32 = 15;

/// One real numeric array of the file.
#[derive(Debug, Clone)]
pub struct Array {
    pub name: String,
    /// Declared dimensions (each ≥ 0; their product is the number of values).
    pub dims: Vec<usize>,
    /// The values, column-major, as `f64`.
    pub values: Vec<f64>,
}

/// What the reader may spend.
#[derive(Debug, Clone, Copy)]
pub struct Limits {
    /// Values (all arrays together).
    pub max_values: usize,
    /// Bytes all compressed elements together may inflate to.
    pub max_inflated_bytes: u64,
}

/// Why a MAT file was refused (the text after `MAT: `).
pub type MatError = String;

/// Why a MAT file was refused: the text, or the values limit passed.
#[derive(Debug, Clone, PartialEq)]
pub enum Refusal {
    Bad(MatError),
    TooManyValues(usize),
}

impl From<String> for Refusal {
    fn from(s: String) -> Self {
        Refusal::Bad(s)
    }
}

#[derive(Clone, Copy)]
struct Endian {
    big: bool,
}

impl Endian {
    fn u32(self, b: &[u8]) -> u32 {
        let a = [b[0], b[1], b[2], b[3]];
        if self.big {
            u32::from_be_bytes(a)
        } else {
            u32::from_le_bytes(a)
        }
    }
}

/// Parse a whole level-5 file (its 128-byte header already checked by the caller).
pub fn parse(bytes: &[u8], limits: Limits) -> Result<Vec<Array>, Refusal> {
    let end = match bytes.get(126..128) {
        Some(b"IM") => Endian { big: false },
        Some(b"MI") => Endian { big: true },
        _ => {
            return Err(Refusal::Bad(
                "not a level-5 MAT file (no `IM`/`MI` endian mark at byte 126)".into(),
            ));
        }
    };
    let mut st = State {
        end,
        limits,
        values: 0,
        inflated: 0,
        out: Vec::new(),
    };
    st.elements(&bytes[128..], 128, 0)?;
    Ok(st.out)
}

struct State {
    end: Endian,
    limits: Limits,
    values: usize,
    inflated: u64,
    out: Vec<Array>,
}

/// One data element: its type, its data, and the offset of the next one.
struct Element<'a> {
    ty: u32,
    data: &'a [u8],
    next: usize,
}

impl State {
    /// The element at `pos` of `buf` (`base`: the file offset of `buf`, for messages).
    fn element<'a>(&self, buf: &'a [u8], pos: usize, base: u64) -> Result<Element<'a>, MatError> {
        let at = base + pos as u64;
        let tag = buf
            .get(pos..pos + 8)
            .ok_or_else(|| format!("byte {at}: a truncated element tag (8 bytes needed)"))?;
        let first = self.end.u32(&tag[..4]);
        // Small element: the byte count in the upper half, data in the tag's second word.
        if first >> 16 != 0 {
            let (ty, n) = (first & 0xFFFF, (first >> 16) as usize);
            if n > 4 {
                return Err(format!(
                    "byte {at}: small element of {n} bytes; allowed 1 to 4"
                ));
            }
            return Ok(Element {
                ty,
                data: &tag[4..4 + n],
                next: pos + 8,
            });
        }
        let n = self.end.u32(&tag[4..]) as usize;
        let left = buf.len() - pos - 8;
        if n > left {
            return Err(format!(
                "byte {at}: element of type {first} declares {n} bytes; only {left} follow"
            ));
        }
        let data = &buf[pos + 8..pos + 8 + n];
        // Compressed elements are not padded; every other one to 8 bytes.
        let next = if first == MI_COMPRESSED {
            pos + 8 + n
        } else {
            (pos + 8 + n).next_multiple_of(8).min(buf.len())
        };
        Ok(Element {
            ty: first,
            data,
            next,
        })
    }

    /// Every element of `buf`, compressed ones inflated (at most `MAX_NESTING` deep).
    fn elements(&mut self, buf: &[u8], base: u64, depth: usize) -> Result<(), Refusal> {
        let mut pos = 0;
        while pos + 8 <= buf.len() {
            let el = self.element(buf, pos, base)?;
            let at = base + pos as u64;
            match el.ty {
                MI_MATRIX => self.matrix(el.data, at + 8)?,
                MI_COMPRESSED => {
                    if depth + 1 > MAX_NESTING {
                        return Err(Refusal::Bad(format!(
                            "byte {at}: compressed element nested {} deep; allowed up to {MAX_NESTING}",
                            depth + 1
                        )));
                    }
                    let inner = self.inflate(el.data, at)?;
                    // Offsets inside an inflated element are counted from its start.
                    self.elements(&inner, 0, depth + 1)?;
                }
                // Anything else at the top level (text, other types) is not a variable.
                _ => {}
            }
            pos = el.next;
        }
        Ok(())
    }

    /// Inflate a zlib stream within what the limit leaves, streamed: a bomb
    /// stops at the cap instead of growing to its declared size.
    fn inflate(&mut self, data: &[u8], at: u64) -> Result<Vec<u8>, Refusal> {
        let cap = self.limits.max_inflated_bytes.saturating_sub(self.inflated);
        let mut out = Vec::new();
        let mut z = flate2::read::ZlibDecoder::new(data).take(cap.saturating_add(1));
        z.read_to_end(&mut out).map_err(|e| {
            Refusal::Bad(format!(
                "byte {at}: compressed element: not a valid zlib stream ({})",
                one_line(&e.to_string())
            ))
        })?;
        if out.len() as u64 > cap {
            return Err(Refusal::Bad(format!(
                "byte {at}: compressed element inflates to more than {cap} bytes, beyond the memory budget's {} for the whole file (raise it with --max-memory-gb)",
                self.limits.max_inflated_bytes
            )));
        }
        self.inflated += out.len() as u64;
        Ok(out)
    }

    /// A miMATRIX element: flags, dimensions, name, real part (imaginary part: skipped).
    fn matrix(&mut self, body: &[u8], base: u64) -> Result<(), Refusal> {
        if body.is_empty() {
            return Ok(());
        }
        let flags = self.element(body, 0, base)?;
        if flags.ty != MI_UINT32 || flags.data.len() < 8 {
            return Err(Refusal::Bad(format!(
                "byte {base}: array flags must be 8 bytes of miUINT32 (type {}, {} bytes)",
                flags.ty,
                flags.data.len()
            )));
        }
        let f = self.end.u32(&flags.data[..4]);
        let (class, complex) = (f & 0xFF, f & 0x800 != 0);
        let dims_el = self.element(body, flags.next, base)?;
        if dims_el.ty != MI_INT32 || dims_el.data.len() % 4 != 0 || dims_el.data.len() < 8 {
            return Err(Refusal::Bad(format!(
                "byte {}: dimensions must be 2 or more miINT32 values (type {}, {} bytes)",
                base + flags.next as u64,
                dims_el.ty,
                dims_el.data.len()
            )));
        }
        let name_el = self.element(body, dims_el.next, base)?;
        let name: String = String::from_utf8_lossy(name_el.data)
            .chars()
            .take(63)
            .flat_map(char::escape_debug)
            .collect();
        let mut dims = Vec::new();
        for c in dims_el.data.chunks_exact(4) {
            let d = self.end.u32(c) as i32;
            if d < 0 {
                return Err(Refusal::Bad(format!(
                    "variable `{name}`: dimension {d}; allowed 0 to {}",
                    i32::MAX
                )));
            }
            dims.push(d as usize);
        }
        let shown = || {
            dims.iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join(" × ")
        };
        let declared = dims
            .iter()
            .try_fold(1usize, |p, d| p.checked_mul(*d))
            .ok_or_else(|| {
                Refusal::Bad(format!(
                    "variable `{name}`: dimensions {} overflow (their product is beyond {})",
                    shown(),
                    usize::MAX
                ))
            })?;
        if !NUMERIC_CLASSES.contains(&class) || complex {
            // Text, cells, structures, sparse and complex arrays are not channels.
            return Ok(());
        }
        if declared > self.limits.max_values.saturating_sub(self.values) {
            return Err(Refusal::TooManyValues(self.limits.max_values));
        }
        if declared == 0 {
            return Ok(());
        }
        let real = self.element(body, name_el.next, base)?;
        let width = match real.ty {
            MI_INT8 | MI_UINT8 => 1,
            MI_INT16 | MI_UINT16 => 2,
            MI_INT32 | MI_UINT32 | MI_SINGLE => 4,
            MI_DOUBLE | MI_INT64 | MI_UINT64 => 8,
            t => {
                return Err(Refusal::Bad(format!(
                    "variable `{name}`: data of type {t}; allowed numeric types 1–7, 9, 12, 13"
                )));
            }
        };
        let stored = real.data.len() / width;
        if stored != declared || real.data.len() % width != 0 {
            return Err(Refusal::Bad(format!(
                "variable `{name}`: its dimensions {} do not hold its {stored} values",
                shown()
            )));
        }
        self.values += declared;
        let e = self.end;
        let values: Vec<f64> = real
            .data
            .chunks_exact(width)
            .map(|c| {
                let mut b = [0u8; 8];
                if e.big {
                    b[..width].copy_from_slice(c);
                    b[..width].reverse();
                } else {
                    b[..width].copy_from_slice(c);
                }
                // `b` holds the little-endian bytes of the value.
                let w4 = [b[0], b[1], b[2], b[3]];
                match real.ty {
                    MI_INT8 => b[0] as i8 as f64,
                    MI_UINT8 => b[0] as f64,
                    MI_INT16 => i16::from_le_bytes([b[0], b[1]]) as f64,
                    MI_UINT16 => u16::from_le_bytes([b[0], b[1]]) as f64,
                    MI_INT32 => i32::from_le_bytes(w4) as f64,
                    MI_UINT32 => u32::from_le_bytes(w4) as f64,
                    MI_SINGLE => f32::from_le_bytes(w4) as f64,
                    MI_INT64 => i64::from_le_bytes(b) as f64,
                    MI_UINT64 => u64::from_le_bytes(b) as f64,
                    _ => f64::from_le_bytes(b),
                }
            })
            .collect();
        self.out.push(Array { name, dims, values });
        Ok(())
    }
}

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    fn el(out: &mut Vec<u8>, ty: u32, data: &[u8]) {
        out.extend(ty.to_le_bytes());
        out.extend((data.len() as u32).to_le_bytes());
        out.extend(data);
        while !out.len().is_multiple_of(8) {
            out.push(0);
        }
    }

    fn matrix(name: &str, dims: &[i32], v: &[f64]) -> Vec<u8> {
        let mut body = Vec::new();
        el(&mut body, MI_UINT32, &[6, 0, 0, 0, 0, 0, 0, 0]);
        let d: Vec<u8> = dims.iter().flat_map(|x| x.to_le_bytes()).collect();
        el(&mut body, MI_INT32, &d);
        el(&mut body, MI_INT8, name.as_bytes());
        let data: Vec<u8> = v.iter().flat_map(|x| x.to_le_bytes()).collect();
        el(&mut body, MI_DOUBLE, &data);
        let mut out = Vec::new();
        el(&mut out, MI_MATRIX, &body);
        out
    }

    fn file(body: &[u8]) -> Vec<u8> {
        let mut b = vec![b' '; 116];
        b.extend([0u8; 8]);
        b.extend([0x00, 0x01, b'I', b'M']);
        b.extend(body);
        b
    }

    fn zlib(data: &[u8]) -> Vec<u8> {
        let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::best());
        z.write_all(data).unwrap();
        z.finish().unwrap()
    }

    fn compressed(inner: &[u8]) -> Vec<u8> {
        let z = zlib(inner);
        let mut out = Vec::new();
        out.extend(MI_COMPRESSED.to_le_bytes());
        out.extend((z.len() as u32).to_le_bytes());
        out.extend(z);
        out
    }

    const WIDE: Limits = Limits {
        max_values: 1 << 20,
        max_inflated_bytes: 1 << 24,
    };

    #[test]
    fn plain_and_compressed_matrices_read_back() {
        let v: Vec<f64> = (0..100).map(f64::from).collect();
        let m = matrix("x", &[100, 1], &v);
        for body in [m.clone(), compressed(&m)] {
            let a = parse(&file(&body), WIDE).unwrap();
            assert_eq!(a.len(), 1);
            assert_eq!(a[0].name, "x");
            assert_eq!(a[0].values, v);
        }
    }

    #[test]
    fn negative_overflowing_and_mismatched_dimensions_are_refused() {
        let v = [1.0; 6];
        for (dims, want) in [
            (vec![-5, 1], "dimension -5"),
            (vec![i32::MAX, i32::MAX, i32::MAX], "overflow"),
            (vec![4, 2], "do not hold its 6 values"),
        ] {
            let e = parse(&file(&matrix("x", &dims, &v)), WIDE).unwrap_err();
            let Refusal::Bad(m) = e else {
                // 2³¹ × 2³¹ × 2³¹ does not overflow on 128-bit targets only.
                panic!("{dims:?}: {e:?}")
            };
            assert!(m.contains(want), "{dims:?}: {m}");
        }
    }

    #[test]
    fn a_bomb_stops_at_the_cap_and_nesting_at_the_limit() {
        // 64 MB of zeros inflated from about 64 kB; the cap is 16 MB.
        let zeros = vec![0u8; 64 << 20];
        let e = parse(&file(&compressed(&zeros)), WIDE).unwrap_err();
        assert!(
            matches!(&e, Refusal::Bad(m) if m.contains("inflates to more than")),
            "{e:?}"
        );
        let mut body = matrix("x", &[100, 1], &[0.0; 100]);
        for _ in 0..5 {
            body = compressed(&body);
        }
        let e = parse(&file(&body), WIDE).unwrap_err();
        assert!(
            matches!(&e, Refusal::Bad(m) if m.contains("nested 3 deep")),
            "{e:?}"
        );
        let mut bad = compressed(&matrix("x", &[100, 1], &[0.0; 100]));
        let n = bad.len();
        bad[n - 20..].fill(0xAA);
        let e = parse(&file(&bad), WIDE).unwrap_err();
        assert!(
            matches!(&e, Refusal::Bad(m) if m.contains("zlib") && !m.contains('\n')),
            "{e:?}"
        );
    }

    #[test]
    fn an_element_longer_than_the_file_is_refused() {
        let mut m = matrix("x", &[100, 1], &[0.0; 100]);
        m[4..8].copy_from_slice(&u32::MAX.to_le_bytes());
        let e = parse(&file(&m), WIDE).unwrap_err();
        assert!(matches!(&e, Refusal::Bad(m) if m.contains("only")), "{e:?}");
    }
}
