//! ROS 2 CDR (XCDR1, little-endian) for the scan messages.
//!
//! A message is the encapsulation header `00 01 00 00` (CDR_LE) then the fields in order,
//! each aligned to its size (float64 to 8) counted from the byte after the header; strings
//! are `u32 length (with the NUL) · bytes · NUL`, sequences `u32 count · elements`.

use crate::perception::Scan;

/// Schema text (`ros2msg`) of `sensor_msgs/msg/LaserScan` with its dependencies.
pub const LASER_SCAN_SCHEMA: &str = "std_msgs/Header header\nfloat32 angle_min\nfloat32 angle_max\nfloat32 angle_increment\nfloat32 time_increment\nfloat32 scan_time\nfloat32 range_min\nfloat32 range_max\nfloat32[] ranges\nfloat32[] intensities\n================================================================================\nMSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n================================================================================\nMSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n";

/// Schema text of the exact scan, `morphoplan_msgs/msg/Scan` (sensor frame, clockwise).
pub const SCAN_SCHEMA: &str = "float64 stamp_s\nfloat64[] angles_rad\nfloat64[] ranges_m\nbool has_quality\nuint8[] quality\n";

const ENCAPSULATION_LE: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// Little-endian CDR writer.
struct Writer(Vec<u8>);

impl Writer {
    fn new() -> Self {
        Self(ENCAPSULATION_LE.to_vec())
    }
    fn align(&mut self, n: usize) {
        while !(self.0.len() - 4).is_multiple_of(n) {
            self.0.push(0);
        }
    }
    fn u32(&mut self, v: u32) {
        self.align(4);
        self.0.extend(v.to_le_bytes());
    }
    fn f32(&mut self, v: f32) {
        self.align(4);
        self.0.extend(v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.align(8);
        self.0.extend(v.to_le_bytes());
    }
    fn string(&mut self, s: &str) {
        self.u32(s.len() as u32 + 1);
        self.0.extend(s.as_bytes());
        self.0.push(0);
    }
}

/// Little-endian CDR reader; `None` on anything short or malformed.
struct Reader<'a> {
    b: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    fn new(b: &'a [u8]) -> Option<Self> {
        (b.get(..2)? == [0x00, 0x01]).then_some(Self { b, pos: 4 })
    }
    fn take(&mut self, n: usize, align: usize) -> Option<&'a [u8]> {
        self.pos += (align - (self.pos - 4) % align) % align;
        let s = self.b.get(self.pos..self.pos.checked_add(n)?)?;
        self.pos += n;
        Some(s)
    }
    fn u32(&mut self) -> Option<u32> {
        Some(u32::from_le_bytes(self.take(4, 4)?.try_into().ok()?))
    }
    fn f32(&mut self) -> Option<f32> {
        Some(f32::from_le_bytes(self.take(4, 4)?.try_into().ok()?))
    }
    fn f64(&mut self) -> Option<f64> {
        Some(f64::from_le_bytes(self.take(8, 8)?.try_into().ok()?))
    }
    fn u8(&mut self) -> Option<u8> {
        Some(self.take(1, 1)?[0])
    }
    fn count(&mut self, elem: usize) -> Option<usize> {
        let n = self.u32()? as usize;
        // A count the remaining bytes cannot hold is corruption, not an allocation request.
        (n.checked_mul(elem)? <= self.b.len().saturating_sub(self.pos)).then_some(n)
    }
}

/// Scan metadata LaserScan needs and `Scan` does not carry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LaserScanInfo {
    /// Shortest valid range, m (`lidar.range_min_m`).
    pub range_min_m: f64,
    /// Longest valid range, m (`lidar.range_max_m`).
    pub range_max_m: f64,
    /// One revolution, s.
    pub scan_time_s: f64,
}

/// `sensor_msgs/msg/LaserScan` for viewers, frame `lidar` in ROS convention (REP 103: angles
/// counter-clockwise), so bearings are negated and reversed. The grid is the scan's first to
/// last bearing evenly spread: exact for the simulator's even scans, approximate for a real
/// RPLIDAR's (replay uses the exact `morphoplan_msgs/msg/Scan`).
pub fn encode_laser_scan(scan: &Scan, info: &LaserScanInfo) -> Vec<u8> {
    let n = scan.ranges_m.len();
    let ccw: Vec<f64> = scan.angles_rad.iter().rev().map(|a| -a).collect();
    let (amin, amax) = (
        ccw.first().copied().unwrap_or(0.0),
        ccw.last().copied().unwrap_or(0.0),
    );
    let inc = if n > 1 {
        (amax - amin) / (n - 1) as f64
    } else {
        0.0
    };
    let mut w = Writer::new();
    let sec = scan.stamp_s.floor();
    w.u32(sec as i32 as u32);
    w.u32(((scan.stamp_s - sec) * 1e9).round().min(999_999_999.0) as u32);
    w.string("lidar");
    for v in [
        amin,
        amax,
        inc,
        info.scan_time_s / n.max(1) as f64,
        info.scan_time_s,
        info.range_min_m,
        info.range_max_m,
    ] {
        w.f32(v as f32);
    }
    w.u32(n as u32);
    for r in scan.ranges_m.iter().rev() {
        w.f32(*r as f32);
    }
    let q = scan.quality.as_deref().unwrap_or(&[]);
    w.u32(q.len() as u32);
    for v in q.iter().rev() {
        w.f32(f32::from(*v));
    }
    w.0
}

/// A LaserScan back into a clockwise sensor-frame `Scan` (f32 precision).
pub fn decode_laser_scan(b: &[u8]) -> Option<Scan> {
    let mut r = Reader::new(b)?;
    let sec = r.u32()? as i32;
    let nsec = r.u32()?;
    let len = r.count(1)?;
    r.take(len, 1)?;
    let f: Vec<f32> = (0..7).map(|_| r.f32()).collect::<Option<_>>()?;
    let n = r.count(4)?;
    let ranges: Vec<f64> = (0..n)
        .map(|_| r.f32().map(f64::from))
        .collect::<Option<_>>()?;
    let m = r.count(4)?;
    let intens: Vec<u8> = (0..m)
        .map(|_| r.f32().map(|v| v.clamp(0.0, 255.0) as u8))
        .collect::<Option<_>>()?;
    let (amin, inc) = (f64::from(f[0]), f64::from(f[2]));
    Some(Scan {
        stamp_s: f64::from(sec) + f64::from(nsec) * 1e-9,
        angles_rad: (0..n).rev().map(|i| -(amin + i as f64 * inc)).collect(),
        ranges_m: ranges.into_iter().rev().collect(),
        quality: (m == n && m > 0).then(|| intens.into_iter().rev().collect()),
    })
}

/// The exact scan, `morphoplan_msgs/msg/Scan`.
pub fn encode_scan(scan: &Scan) -> Vec<u8> {
    let mut w = Writer::new();
    w.f64(scan.stamp_s);
    for v in [&scan.angles_rad, &scan.ranges_m] {
        w.u32(v.len() as u32);
        v.iter().for_each(|x| w.f64(*x));
    }
    w.0.push(u8::from(scan.quality.is_some()));
    let q = scan.quality.as_deref().unwrap_or(&[]);
    w.u32(q.len() as u32);
    w.0.extend_from_slice(q);
    w.0
}

/// Inverse of [`encode_scan`]; `None` when malformed.
pub fn decode_scan(b: &[u8]) -> Option<Scan> {
    let mut r = Reader::new(b)?;
    let stamp_s = r.f64()?;
    let mut seq = || -> Option<Vec<f64>> {
        let n = r.count(8)?;
        (0..n).map(|_| r.f64()).collect()
    };
    let angles_rad = seq()?;
    let ranges_m = seq()?;
    let has_q = r.u8()? != 0;
    let m = r.count(1)?;
    let q = r.take(m, 1)?.to_vec();
    Some(Scan {
        stamp_s,
        angles_rad,
        ranges_m,
        quality: has_q.then_some(q),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scan() -> Scan {
        Scan {
            stamp_s: 12.25,
            angles_rad: vec![0.0, 0.5, 1.0],
            ranges_m: vec![1.0, 0.0, 2.5],
            quality: Some(vec![10, 0, 47]),
        }
    }

    #[test]
    fn exact_scan_roundtrips_bit_for_bit() {
        assert_eq!(decode_scan(&encode_scan(&scan())), Some(scan()));
    }

    #[test]
    fn laser_scan_layout_golden_prefix() {
        let info = LaserScanInfo {
            range_min_m: 0.02,
            range_max_m: 12.0,
            scan_time_s: 0.1,
        };
        let b = encode_laser_scan(&scan(), &info);
        // encapsulation, sec = 12, nanosec = 250 000 000, frame_id "lidar\0" (len 6), pad 2.
        assert_eq!(b[..4], [0, 1, 0, 0]);
        assert_eq!(b[4..8], 12u32.to_le_bytes());
        assert_eq!(b[8..12], 250_000_000u32.to_le_bytes());
        assert_eq!(b[12..16], 6u32.to_le_bytes());
        assert_eq!(&b[16..24], b"lidar\0\0\0");
        // angle_min = −1.0 (the last clockwise bearing, negated).
        assert_eq!(b[24..28], (-1.0f32).to_le_bytes());
        let back = decode_laser_scan(&b).unwrap();
        assert_eq!(back.ranges_m, scan().ranges_m);
        assert!(back
            .angles_rad
            .iter()
            .zip(&scan().angles_rad)
            .all(|(a, b)| (a - b).abs() < 1e-6));
        assert_eq!(back.quality, scan().quality);
    }

    #[test]
    fn garbage_is_none_not_a_panic() {
        assert_eq!(decode_scan(&[0, 1, 0, 0, 1, 2]), None);
        assert_eq!(
            decode_laser_scan(&[
                0, 1, 0, 0, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0x7F
            ]),
            None
        );
    }
}
