//! Inputs read within a bound: the size from the metadata where the input
//! is a regular file, a byte limit for anything else (devices, FIFOs,
//! pipes), refused above it with one line; text without its byte-order mark;
//! lines read through a buffer within a bound on the whole and on one line.

use std::path::{Path, PathBuf};

/// An input could not be read within its bound.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    #[error("cannot read `{path}`: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("cannot read `{path}`: it is a folder")]
    Folder { path: PathBuf },
    #[error("`{path}`: line {line} is longer than {max} bytes, the most allowed ({why})")]
    LineTooLong {
        path: PathBuf,
        line: usize,
        max: u64,
        why: String,
    },
    #[error("`{path}`: {kind} of {size}; allowed up to {limit} bytes ({why})")]
    TooLarge {
        path: PathBuf,
        kind: &'static str,
        /// `N bytes` for a file, `more than N bytes` where the reading stopped.
        size: String,
        limit: u64,
        why: String,
    },
}

/// What kind of thing `meta` describes, for a message.
fn kind_of(meta: &std::fs::Metadata) -> &'static str {
    let ft = meta.file_type();
    if ft.is_file() {
        return "a file";
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if ft.is_char_device() {
            return "a character device";
        }
        if ft.is_block_device() {
            return "a block device";
        }
        if ft.is_fifo() {
            return "a FIFO or pipe";
        }
        if ft.is_socket() {
            return "a socket";
        }
    }
    "a stream"
}

/// The size of `path` where it is a regular file (`None` for a device, FIFO
/// or pipe, whose metadata says nothing about what it will give).
pub fn regular_size(path: &Path) -> Option<u64> {
    std::fs::metadata(path)
        .ok()
        .filter(|m| m.is_file())
        .map(|m| m.len())
}

/// The metadata of an input and what it is; a folder is refused.
fn input_meta(path: &Path) -> Result<(std::fs::Metadata, &'static str), ReadError> {
    let meta = std::fs::metadata(path).map_err(|source| ReadError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    if meta.is_dir() {
        return Err(ReadError::Folder {
            path: path.to_path_buf(),
        });
    }
    let kind = kind_of(&meta);
    Ok((meta, kind))
}

/// Read all of `path`, at most `limit` bytes: a regular file larger than
/// that is refused from its size before anything is read; anything else
/// (`/dev/zero`, a FIFO, a pipe, `/dev/stdin`) is read up to the limit and
/// refused beyond it. `why` says where the limit comes from (the message
/// names it).
pub fn read_bounded(path: &Path, limit: u64, why: &str) -> Result<Vec<u8>, ReadError> {
    use std::io::Read;
    let io = |source| ReadError::Io {
        path: path.to_path_buf(),
        source,
    };
    let (meta, kind) = input_meta(path)?;
    let too_large = |size: String| ReadError::TooLarge {
        path: path.to_path_buf(),
        kind,
        size,
        limit,
        why: why.to_string(),
    };
    if meta.is_file() && meta.len() > limit {
        return Err(too_large(format!("{} bytes", meta.len())));
    }
    let file = std::fs::File::open(path).map_err(io)?;
    let mut bytes = Vec::new();
    if meta.is_file() {
        bytes.reserve_exact(meta.len() as usize);
    }
    file.take(limit.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > limit {
        return Err(too_large(format!("more than {limit} bytes")));
    }
    Ok(bytes)
}

/// [`read_bounded`] as UTF-8 text (a leading byte-order mark removed).
pub fn read_text_bounded(path: &Path, limit: u64, why: &str) -> Result<String, ReadError> {
    let bytes = read_bounded(path, limit, why)?;
    let mut text = String::from_utf8(bytes).map_err(|e| ReadError::Io {
        path: path.to_path_buf(),
        source: std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("not UTF-8 text (byte {})", e.utf8_error().valid_up_to()),
        ),
    })?;
    if text.starts_with('\u{feff}') {
        text.drain(..3);
    }
    Ok(text)
}

/// The lines of a text input, read through a buffer within two bounds
/// ([`lines_bounded`]): the whole input and one line. Each item is a line
/// without its `\n` or `\r\n` (the first without a byte-order mark), or the
/// one error that ends the reading.
pub struct BoundedLines {
    path: PathBuf,
    reader: std::io::BufReader<std::fs::File>,
    kind: &'static str,
    limit: u64,
    why: String,
    max_line: u64,
    line_why: String,
    read: u64,
    line: usize,
    done: bool,
}

/// Open `path` to be read line by line, at most `limit.0` bytes in all and
/// `max_line.0` in one line: a regular file larger than `limit.0` is
/// refused from its size before anything is read; a device, FIFO or pipe is
/// read up to a bound and refused there, so `/dev/zero` (one endless line)
/// costs `max_line.0` bytes, not the whole limit. The second of each pair
/// says where the bound comes from (the message names it).
pub fn lines_bounded(
    path: &Path,
    limit: (u64, &str),
    max_line: (u64, &str),
) -> Result<BoundedLines, ReadError> {
    let ((limit, why), (max_line, line_why)) = (limit, max_line);
    let io = |source| ReadError::Io {
        path: path.to_path_buf(),
        source,
    };
    let (meta, kind) = input_meta(path)?;
    if meta.is_file() && meta.len() > limit {
        return Err(ReadError::TooLarge {
            path: path.to_path_buf(),
            kind,
            size: format!("{} bytes", meta.len()),
            limit,
            why: why.to_string(),
        });
    }
    let file = std::fs::File::open(path).map_err(io)?;
    Ok(BoundedLines {
        path: path.to_path_buf(),
        reader: std::io::BufReader::new(file),
        kind,
        limit,
        why: why.to_string(),
        max_line,
        line_why: line_why.to_string(),
        read: 0,
        line: 0,
        done: false,
    })
}

impl BoundedLines {
    /// Bytes read so far.
    pub fn bytes_read(&self) -> u64 {
        self.read
    }

    fn fail(&mut self, e: ReadError) -> Option<Result<String, ReadError>> {
        self.done = true;
        Some(Err(e))
    }
}

impl Iterator for BoundedLines {
    type Item = Result<String, ReadError>;

    fn next(&mut self) -> Option<Self::Item> {
        use std::io::{BufRead, Read};
        if self.done {
            return None;
        }
        // One byte past the line's bound or the input's, whichever is nearer.
        let room = self.max_line.min(self.limit - self.read);
        let mut buf = Vec::new();
        let n = match (&mut self.reader)
            .take(room.saturating_add(2))
            .read_until(b'\n', &mut buf)
        {
            Ok(n) => n,
            Err(source) => {
                let path = self.path.clone();
                return self.fail(ReadError::Io { path, source });
            }
        };
        if n == 0 {
            self.done = true;
            return None;
        }
        self.line += 1;
        self.read += n as u64;
        if buf.last() == Some(&b'\n') {
            buf.pop();
            if buf.last() == Some(&b'\r') {
                buf.pop();
            }
        }
        if self.read > self.limit {
            let e = ReadError::TooLarge {
                path: self.path.clone(),
                kind: self.kind,
                size: format!("more than {} bytes", self.limit),
                limit: self.limit,
                why: self.why.clone(),
            };
            return self.fail(e);
        }
        if buf.len() as u64 > self.max_line {
            let e = ReadError::LineTooLong {
                path: self.path.clone(),
                line: self.line,
                max: self.max_line,
                why: self.line_why.clone(),
            };
            return self.fail(e);
        }
        if self.line == 1 && buf.starts_with("\u{feff}".as_bytes()) {
            buf.drain(..3);
        }
        match String::from_utf8(buf) {
            Ok(s) => Some(Ok(s)),
            Err(e) => {
                let e = ReadError::Io {
                    path: self.path.clone(),
                    source: std::io::Error::new(
                        std::io::ErrorKind::InvalidData,
                        format!(
                            "line {}: not UTF-8 text (byte {})",
                            self.line,
                            e.utf8_error().valid_up_to()
                        ),
                    ),
                };
                self.fail(e)
            }
        }
    }
}

/// The largest run or sweep file read (they are a few kB; the TOML parser
/// needs several times the text in memory).
pub const MAX_TEXT_INPUT_BYTES: u64 = 16 << 20;
