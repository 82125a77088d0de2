//! TensorBoard event files: every run directory gets `tb/`, with the scalars of `progress.csv`
//! twice, by iteration (`iteration/COLUMN`) and by robot step (`env_steps/COLUMN`), so
//! `tensorboard --logdir runs/` shows the runs beside each other.
//!
//! An event file is a sequence of records, each `u64` length (little-endian), the masked
//! CRC-32C of those eight bytes, the payload, and the masked CRC-32C of the payload (TFRecord's
//! framing); the mask is `((crc >> 15) | (crc << 17)) + 0xa282ead8`. Each payload is a
//! serialised `tensorflow.Event`: the first says `file_version = "brain.Event:2"`, every later
//! one holds a `Summary` of `simple_value` scalars. Only the fields used here are declared.
//!
//! A run (or a resumed run) opens a new file, named by the time it starts, and writes each
//! iteration's events before that iteration's checkpoint, as it appends `progress.csv`. So a
//! resumed run's file starts after the checkpoint it continues, and TensorBoard, which reads a
//! directory's files in name order, shows one curve. (An iteration whose checkpoint failed can
//! be in the old file and again in the new one, with the same values: the resume is bitwise.)
//! Run comparisons skip `tb/`: its events carry wall times.

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

use anyhow::{Context, Result};
use prost::Message;

/// The directory of a run's event files.
pub const TB_DIR: &str = "tb";

/// The part of `tensorflow.Event` written here.
#[derive(Clone, PartialEq, prost::Message)]
struct Event {
    /// Seconds since the Unix epoch.
    #[prost(double, tag = "1")]
    wall_time: f64,
    /// The step of the summary's values.
    #[prost(int64, tag = "2")]
    step: i64,
    /// A version line or a summary.
    #[prost(oneof = "What", tags = "3, 5")]
    what: Option<What>,
}

/// `tensorflow.Event.what`.
#[derive(Clone, PartialEq, prost::Oneof)]
enum What {
    /// The first event of a file.
    #[prost(string, tag = "3")]
    FileVersion(String),
    /// Scalars.
    #[prost(message, tag = "5")]
    Summary(Summary),
}

/// `tensorflow.Summary`.
#[derive(Clone, PartialEq, prost::Message)]
struct Summary {
    #[prost(message, repeated, tag = "1")]
    value: Vec<SummaryValue>,
}

/// `tensorflow.Summary.Value` with a `simple_value`.
#[derive(Clone, PartialEq, prost::Message)]
struct SummaryValue {
    #[prost(string, tag = "1")]
    tag: String,
    #[prost(float, tag = "2")]
    simple_value: f32,
}

/// The columns of `progress.csv` that are the steps, not scalars to plot.
const STEP_COLUMNS: [&str; 2] = ["Iteration", "EnvSteps"];

/// One event file of a run, open for appending.
pub struct EventWriter {
    file: File,
    path: PathBuf,
}

impl EventWriter {
    /// Creates `run_dir/tb/` if needed and a new event file in it, named by the time now.
    pub fn create(run_dir: &Path) -> Result<Self> {
        let dir = run_dir.join(TB_DIR);
        std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
        let now = SystemTime::now().duration_since(UNIX_EPOCH).unwrap_or_default();
        let path = dir.join(format!(
            "events.out.tfevents.{:010}.{:09}.snn4hrl.{}",
            now.as_secs(),
            now.subsec_nanos(),
            std::process::id()
        ));
        let file = OpenOptions::new()
            .create_new(true)
            .append(true)
            .open(&path)
            .with_context(|| format!("cannot create {}", path.display()))?;
        let mut writer = EventWriter { file, path };
        let version =
            Event { wall_time: now.as_secs_f64(), step: 0, what: Some(What::FileVersion("brain.Event:2".into())) };
        writer.write(&version)?;
        Ok(writer)
    }

    /// Writes one `progress.csv` row (`header` its column names, `row` its fields as the CSV
    /// holds them) as scalars at its iteration and at its robot steps, and flushes them to the
    /// disk. A field that is not a number is left out.
    pub fn row(&mut self, header: &[String], row: &[String]) -> Result<()> {
        let row: Vec<Option<f64>> = row.iter().map(|f| f.parse::<f64>().ok()).collect();
        let at = |name: &str| header.iter().position(|h| h == name).and_then(|i| row.get(i).copied().flatten());
        let (Some(iteration), Some(env_steps)) = (at("Iteration"), at("EnvSteps")) else {
            anyhow::bail!("a progress row without Iteration and EnvSteps");
        };
        let wall_time = SystemTime::now().duration_since(UNIX_EPOCH).unwrap_or_default().as_secs_f64();
        for (prefix, step) in [("iteration", iteration), ("env_steps", env_steps)] {
            let value = header
                .iter()
                .zip(&row)
                .filter(|(name, _)| !STEP_COLUMNS.contains(&name.as_str()))
                .filter_map(|(name, v)| {
                    Some(SummaryValue { tag: format!("{prefix}/{name}"), simple_value: (*v)? as f32 })
                })
                .collect();
            let event = Event { wall_time, step: step as i64, what: Some(What::Summary(Summary { value })) };
            self.write(&event)?;
        }
        self.file.sync_data().with_context(|| format!("cannot write {}", self.path.display()))
    }

    /// Appends one framed record.
    fn write(&mut self, event: &Event) -> Result<()> {
        self.file
            .write_all(&record(&event.encode_to_vec()))
            .with_context(|| format!("cannot write {}", self.path.display()))
    }
}

/// TFRecord's framing of `payload`.
fn record(payload: &[u8]) -> Vec<u8> {
    let length = (payload.len() as u64).to_le_bytes();
    let mut out = Vec::with_capacity(payload.len() + 16);
    out.extend_from_slice(&length);
    out.extend_from_slice(&masked_crc(&length).to_le_bytes());
    out.extend_from_slice(payload);
    out.extend_from_slice(&masked_crc(payload).to_le_bytes());
    out
}

/// The CRC-32C of `bytes`, masked as TFRecord stores it.
fn masked_crc(bytes: &[u8]) -> u32 {
    let crc = crc32c::crc32c(bytes);
    crc.rotate_right(15).wrapping_add(0xa282_ead8)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Splits an event file into its payloads, checking every length and checksum.
    fn payloads(bytes: &[u8]) -> Vec<Vec<u8>> {
        let mut out = Vec::new();
        let mut at = 0;
        while at < bytes.len() {
            let length: [u8; 8] = bytes[at..at + 8].try_into().unwrap();
            assert_eq!(u32::from_le_bytes(bytes[at + 8..at + 12].try_into().unwrap()), masked_crc(&length));
            let n = u64::from_le_bytes(length) as usize;
            let payload = &bytes[at + 12..at + 12 + n];
            assert_eq!(u32::from_le_bytes(bytes[at + 12 + n..at + 16 + n].try_into().unwrap()), masked_crc(payload));
            out.push(payload.to_vec());
            at += 16 + n;
        }
        out
    }

    #[test]
    fn crc32c_and_its_mask_give_the_known_values() {
        // CRC-32C of "123456789" is 0xE3069283 (the catalogue's check value).
        assert_eq!(crc32c::crc32c(b"123456789"), 0xe306_9283);
        // Masked: rotated right by 15 bits (0x2507c60d), plus 0xa282ead8.
        assert_eq!(masked_crc(b"123456789"), 0xc78a_b0e5);
        // An empty record: eight zero bytes of length, their masked CRC, and the empty
        // payload's (the CRC of nothing is 0, so its mask alone).
        let r = record(&[]);
        assert_eq!(r.len(), 16);
        assert_eq!(&r[..8], &[0; 8]);
        assert_eq!(u32::from_le_bytes(r[8..12].try_into().unwrap()), masked_crc(&[0; 8]));
        assert_eq!(u32::from_le_bytes(r[12..16].try_into().unwrap()), 0xa282_ead8);
    }

    #[test]
    fn a_row_becomes_scalars_by_iteration_and_by_robot_step() {
        let dir = std::env::temp_dir().join(format!("snn4hrl-tb-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let header: Vec<String> = ["Iteration", "AverageReturn", "EnvSteps", "Time"].map(String::from).to_vec();
        let mut w = EventWriter::create(&dir).unwrap();
        let fields = |f: [&str; 4]| f.map(String::from).to_vec();
        w.row(&header, &fields(["0", "1.5", "5000", "0.25"])).unwrap();
        w.row(&header, &fields(["1", "-2", "10000", "not a number"])).unwrap();
        let files: Vec<_> = std::fs::read_dir(dir.join(TB_DIR)).unwrap().map(|e| e.unwrap().path()).collect();
        assert_eq!(files.len(), 1);
        assert!(files[0].file_name().unwrap().to_str().unwrap().starts_with("events.out.tfevents."));
        let events: Vec<Event> =
            payloads(&std::fs::read(&files[0]).unwrap()).iter().map(|p| Event::decode(p.as_slice()).unwrap()).collect();
        assert_eq!(events.len(), 5, "the version line, then two events per row");
        assert_eq!(events[0].what, Some(What::FileVersion("brain.Event:2".into())));
        let scalars = |e: &Event| match &e.what {
            Some(What::Summary(s)) => s.value.iter().map(|v| (v.tag.clone(), v.simple_value)).collect::<Vec<_>>(),
            other => panic!("not a summary: {other:?}"),
        };
        assert_eq!(events[1].step, 0);
        assert_eq!(scalars(&events[1]), [("iteration/AverageReturn".into(), 1.5), ("iteration/Time".into(), 0.25)]);
        assert_eq!(events[2].step, 5000);
        assert_eq!(scalars(&events[2]), [("env_steps/AverageReturn".into(), 1.5), ("env_steps/Time".into(), 0.25)]);
        assert_eq!((events[3].step, events[4].step), (1, 10000));
        assert_eq!(
            scalars(&events[4]),
            [("env_steps/AverageReturn".into(), -2.0)],
            "the field that is no number is left out"
        );
        // A second writer (a resumed run) opens a file of its own.
        drop(w);
        EventWriter::create(&dir).unwrap();
        assert_eq!(std::fs::read_dir(dir.join(TB_DIR)).unwrap().count(), 2);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
