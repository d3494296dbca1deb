//! MCAP recording of every topic, for Foxglove Studio and the `mcap` tools: JSON-encoded
//! messages with JSON schemas (derived from the messages' own shape), plus the vehicle pose as a
//! `foxglove.FrameTransform` on `/tf` so the 3D panel shows the flight. Log times are simulation
//! time (ns).

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use serde::Serialize;

use super::RecordError;
use serde_json::{json, Value};

const FRAME_TRANSFORM_SCHEMA: &str = r#"{
  "title": "foxglove.FrameTransform",
  "type": "object",
  "properties": {
    "timestamp": {"type": "object", "properties": {"sec": {"type": "integer"}, "nsec": {"type": "integer"}}},
    "parent_frame_id": {"type": "string"},
    "child_frame_id": {"type": "string"},
    "translation": {"type": "object", "properties": {"x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}}},
    "rotation": {"type": "object", "properties": {"x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}, "w": {"type": "number"}}}
  }
}"#;

/// A JSON schema with the shape of `example` (objects, arrays, numbers, integers, booleans).
pub fn schema_of(example: &Value) -> Value {
    match example {
        Value::Object(m) => {
            let props: serde_json::Map<String, Value> = m.iter().map(|(k, v)| (k.clone(), schema_of(v))).collect();
            json!({"type": "object", "properties": props})
        }
        Value::Array(a) => match a.first() {
            Some(first) => json!({"type": "array", "items": schema_of(first)}),
            None => json!({"type": "array"}),
        },
        Value::Number(n) if n.is_f64() => json!({"type": "number"}),
        Value::Number(_) => json!({"type": "integer"}),
        Value::Bool(_) => json!({"type": "boolean"}),
        Value::String(_) => json!({"type": "string"}),
        Value::Null => json!({}),
    }
}

/// An MCAP file being written: one channel per topic (created on the topic's first message, with a
/// JSON schema derived from it), messages JSON-encoded, log time the simulation time in ns.
pub struct McapRecorder {
    writer: mcap::Writer<BufWriter<File>>,
    channels: BTreeMap<String, u16>,
    sequence: u32,
    path: PathBuf,
    buffer: Vec<u8>,
}

fn err(path: &Path, e: impl Into<Box<dyn std::error::Error + Send + Sync>>) -> RecordError {
    RecordError::file(path, e)
}

impl McapRecorder {
    /// Creates (truncates) the file at `path` with the `rotorsim` profile; nothing is written until
    /// the first message.
    pub fn create(path: &Path) -> Result<Self, RecordError> {
        let file = File::create(path).map_err(|e| err(path, e))?;
        let writer = mcap::WriteOptions::new()
            .profile("rotorsim")
            .library(concat!("rotorsim ", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::new(file))
            .map_err(|e| err(path, e))?;
        Ok(McapRecorder {
            writer,
            channels: BTreeMap::new(),
            sequence: 0,
            path: path.to_path_buf(),
            buffer: Vec::with_capacity(1024),
        })
    }

    fn channel(&mut self, topic: &str, schema_name: &str, schema: &[u8]) -> Result<u16, RecordError> {
        if let Some(id) = self.channels.get(topic) {
            return Ok(*id);
        }
        let schema_id = self
            .writer
            .add_schema(schema_name, "jsonschema", schema)
            .map_err(|e| err(&self.path, e))?;
        let id = self
            .writer
            .add_channel(schema_id, topic, "json", &BTreeMap::new())
            .map_err(|e| err(&self.path, e))?;
        self.channels.insert(topic.to_string(), id);
        Ok(id)
    }

    fn write_value(
        &mut self,
        topic: &str,
        schema_name: &str,
        time_ns: u64,
        value: &Value,
        schema: Option<&str>,
    ) -> Result<(), RecordError> {
        let id = match schema {
            Some(s) => self.channel(topic, schema_name, s.as_bytes())?,
            None => {
                let s = schema_of(value).to_string();
                self.channel(topic, schema_name, s.as_bytes())?
            }
        };
        let data = serde_json::to_vec(value).map_err(|e| err(&self.path, e))?;
        self.sequence += 1;
        let header = mcap::records::MessageHeader {
            channel_id: id,
            sequence: self.sequence,
            log_time: time_ns,
            publish_time: time_ns,
        };
        self.writer
            .write_to_known_channel(&header, &data)
            .map_err(|e| err(&self.path, e))
    }

    /// Records one message of `topic` (schema named `type_name`) at simulation time `time_ns`.
    pub fn write<T: Serialize>(
        &mut self,
        topic: &str,
        type_name: &str,
        time_ns: u64,
        message: &T,
    ) -> Result<(), RecordError> {
        let Some(&id) = self.channels.get(topic) else {
            // First message of the topic: derive its schema from it.
            let value = serde_json::to_value(message).map_err(|e| err(&self.path, e))?;
            return self.write_value(topic, type_name, time_ns, &value, None);
        };
        self.buffer.clear();
        serde_json::to_writer(&mut self.buffer, message).map_err(|e| err(&self.path, e))?;
        self.sequence += 1;
        let header = mcap::records::MessageHeader {
            channel_id: id,
            sequence: self.sequence,
            log_time: time_ns,
            publish_time: time_ns,
        };
        self.writer
            .write_to_known_channel(&header, &self.buffer)
            .map_err(|e| err(&self.path, e))
    }

    /// Records a vehicle pose as a Foxglove frame transform world → `<vehicle>/base_link`.
    pub fn write_pose(
        &mut self,
        vehicle: &str,
        time_ns: u64,
        position: &[f64; 3],
        q_wxyz: &[f64; 4],
    ) -> Result<(), RecordError> {
        let value = json!({
            "timestamp": {"sec": time_ns / 1_000_000_000, "nsec": time_ns % 1_000_000_000},
            "parent_frame_id": "world",
            "child_frame_id": format!("{vehicle}/base_link"),
            "translation": {"x": position[0], "y": position[1], "z": position[2]},
            "rotation": {"x": q_wxyz[1], "y": q_wxyz[2], "z": q_wxyz[3], "w": q_wxyz[0]},
        });
        self.write_value(
            "/tf",
            "foxglove.FrameTransform",
            time_ns,
            &value,
            Some(FRAME_TRANSFORM_SCHEMA),
        )
    }

    /// Writes the summary section and footer and flushes the file, reporting the I/O error a drop
    /// could only swallow. Call it once, at the end of the run.
    pub fn finish(&mut self) -> Result<(), RecordError> {
        self.writer.finish().map(|_| ()).map_err(|e| err(&self.path, e))
    }
}

/// Messages of an MCAP file: (topic, log time ns, JSON value), in file order (for tests and
/// tools).
pub fn read_messages(path: &Path) -> Result<Vec<(String, u64, Value)>, RecordError> {
    let bytes = std::fs::read(path).map_err(|e| err(path, e))?;
    let mut out = Vec::new();
    for m in mcap::MessageStream::new(&bytes).map_err(|e| err(path, e))? {
        let m = m.map_err(|e| err(path, e))?;
        let v: Value = serde_json::from_slice(&m.data).map_err(|e| err(path, e))?;
        out.push((m.channel.topic.clone(), m.log_time, v));
    }
    Ok(out)
}
