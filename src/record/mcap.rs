//! The MCAP container, written and read by hand (no crate): only what flight records use.
//!
//! File: `magic · Header · (Schema | Channel | Message | Metadata)* · DataEnd · Footer · magic`,
//! with `magic = 89 4D 43 41 50 30 0D 0A` ("\x89MCAP0\r\n"). Every record is
//! `opcode u8 · length u64 LE · content[length]`. Inside: integers little-endian, strings
//! `u32 length · UTF-8`, byte blobs `u32 length · bytes` (a Message's data runs to the record's
//! end), maps `u32 byte length · (key string · value string)*`. No chunks, no summary section,
//! CRCs 0 ("not computed"), all of which the specification allows.

/// The 8-byte magic at both ends of the file.
pub const MAGIC: [u8; 8] = [0x89, b'M', b'C', b'A', b'P', b'0', b'\r', b'\n'];

/// Record opcodes (MCAP specification, "Records").
pub mod op {
    pub const HEADER: u8 = 0x01;
    pub const FOOTER: u8 = 0x02;
    pub const SCHEMA: u8 = 0x03;
    pub const CHANNEL: u8 = 0x04;
    pub const MESSAGE: u8 = 0x05;
    pub const METADATA: u8 = 0x0C;
    pub const DATA_END: u8 = 0x0F;
}

/// Builds one record's content.
#[derive(Debug, Default)]
pub struct Content(pub Vec<u8>);

impl Content {
    pub fn u16(mut self, v: u16) -> Self {
        self.0.extend(v.to_le_bytes());
        self
    }
    pub fn u32(mut self, v: u32) -> Self {
        self.0.extend(v.to_le_bytes());
        self
    }
    pub fn u64(mut self, v: u64) -> Self {
        self.0.extend(v.to_le_bytes());
        self
    }
    pub fn str(self, s: &str) -> Self {
        self.blob(s.as_bytes())
    }
    pub fn blob(mut self, b: &[u8]) -> Self {
        self.0.extend((b.len() as u32).to_le_bytes());
        self.0.extend_from_slice(b);
        self
    }
    pub fn map(mut self, kv: &[(String, String)]) -> Self {
        let mut inner = Content::default();
        for (k, v) in kv {
            inner = inner.str(k).str(v);
        }
        self.0.extend((inner.0.len() as u32).to_le_bytes());
        self.0.extend(inner.0);
        self
    }
    pub fn raw(mut self, b: &[u8]) -> Self {
        self.0.extend_from_slice(b);
        self
    }
}

/// Appends `opcode · length · content` to `out`.
pub fn frame(out: &mut Vec<u8>, opcode: u8, content: &Content) {
    out.push(opcode);
    out.extend((content.0.len() as u64).to_le_bytes());
    out.extend_from_slice(&content.0);
}

/// Reads fields out of a record's content; every read is bounds-checked.
#[derive(Debug)]
pub struct Fields<'a> {
    b: &'a [u8],
    pos: usize,
}

impl<'a> Fields<'a> {
    pub fn new(b: &'a [u8]) -> Self {
        Self { b, pos: 0 }
    }
    fn take(&mut self, n: usize) -> Option<&'a [u8]> {
        let s = self.b.get(self.pos..self.pos.checked_add(n)?)?;
        self.pos += n;
        Some(s)
    }
    pub fn u16(&mut self) -> Option<u16> {
        Some(u16::from_le_bytes(self.take(2)?.try_into().ok()?))
    }
    pub fn u32(&mut self) -> Option<u32> {
        Some(u32::from_le_bytes(self.take(4)?.try_into().ok()?))
    }
    pub fn u64(&mut self) -> Option<u64> {
        Some(u64::from_le_bytes(self.take(8)?.try_into().ok()?))
    }
    pub fn blob(&mut self) -> Option<&'a [u8]> {
        let n = self.u32()? as usize;
        self.take(n)
    }
    pub fn str(&mut self) -> Option<String> {
        String::from_utf8(self.blob()?.to_vec()).ok()
    }
    pub fn map(&mut self) -> Option<Vec<(String, String)>> {
        let mut inner = Fields::new(self.blob()?);
        let mut kv = Vec::new();
        while inner.pos < inner.b.len() {
            kv.push((inner.str()?, inner.str()?));
        }
        Some(kv)
    }
    pub fn rest(&mut self) -> &'a [u8] {
        let s = &self.b[self.pos.min(self.b.len())..];
        self.pos = self.b.len();
        s
    }
}

/// Splits `bytes` (after the magic) into `(opcode, content)` records, stopping at the first
/// incomplete one: a file cut short reads back up to the cut.
pub fn records(bytes: &[u8]) -> impl Iterator<Item = (u8, &[u8])> {
    let mut pos = 0usize;
    std::iter::from_fn(move || {
        let op = *bytes.get(pos)?;
        let len = u64::from_le_bytes(bytes.get(pos + 1..pos + 9)?.try_into().ok()?);
        let start = pos + 9;
        let end = start.checked_add(usize::try_from(len).ok()?)?;
        let content = bytes.get(start..end)?;
        pos = end;
        Some((op, content))
    })
}
