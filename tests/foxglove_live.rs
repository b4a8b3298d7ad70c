//! `--foxglove-live`: WebSocket clients speaking the Foxglove protocol (subprotocol
//! `foxglove.sdk.v1`, as the Foxglove app does) are offered the six sample channels of the MCAP with
//! schemas that decode the messages, receive for their subscriptions exactly the messages the
//! MCAP recording of the same run holds (same log times, same bytes: both come from one
//! encoder), and a client that joins in the middle of the run is sent the scene at once.
//! Every read has a timeout, so a server that never advertises or never sends fails the test.

mod common;
use base64::Engine;
use common::*;
use prost_reflect::{DescriptorPool, DynamicMessage};
use serde_json::{json, Value};
use std::collections::{BTreeMap, HashMap};
use std::io::{BufRead, BufReader};
use std::net::TcpStream;
use std::path::Path;
use std::process::{Child, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};
use tungstenite::client::IntoClientRequest;
use tungstenite::{Message, WebSocket};

/// 1 s at 5 ms, played at real speed: samples k = 0..=200.
const SCENARIO: &str = "name: live_check\nduration_s: 1.0\ncontroller: {kind: open_loop, period_s: 0.005, source: constant, voltage_v: 1.0}\n";
const SAMPLES: usize = 201;
/// `/tf` and `/scene` come every 40 ms of simulation time: t = 0, 0.04, ..., 1.0 s.
const DISPLAY_SAMPLES: usize = 26;
const VOLTAGE_V: f64 = 1.0;
/// The longest any single step may take (a read, the server starting, the run ending).
const STEP_TIMEOUT: Duration = Duration::from_secs(60);

/// A `stewart-run --foxglove-live=0` child and the port it reports on stderr.
struct LiveServer {
    child: Child,
    port: u16,
}

impl LiveServer {
    fn start(args: &[&str]) -> LiveServer {
        let mut child = stewart_run()
            .arg("--foxglove-live=0")
            .args(args)
            .current_dir(repo_root())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // The server prints its address once it is listening; the rest of stderr is echoed.
        let stderr = BufReader::new(child.stderr.take().unwrap());
        let (port_tx, port_rx) = mpsc::channel();
        std::thread::spawn(move || {
            for line in stderr.lines().map_while(Result::ok) {
                eprintln!("stewart-run: {line}");
                if let Some(rest) = line.split("ws://127.0.0.1:").nth(1) {
                    let digits: String = rest.chars().take_while(char::is_ascii_digit).collect();
                    let _ = port_tx.send(digits.parse::<u16>().unwrap());
                }
            }
        });
        let port = port_rx
            .recv_timeout(STEP_TIMEOUT)
            .expect("stewart-run prints the ws:// address it serves on");
        LiveServer { child, port }
    }

    /// Waits (bounded) for the run to end and returns its exit code.
    fn wait(&mut self) -> Option<i32> {
        let deadline = Instant::now() + STEP_TIMEOUT;
        loop {
            if let Some(status) = self.child.try_wait().unwrap() {
                return status.code();
            }
            if Instant::now() > deadline {
                let _ = self.child.kill();
                panic!("stewart-run did not exit after its clients disconnected");
            }
            std::thread::sleep(Duration::from_millis(50));
        }
    }
}

/// A failed test does not leave the server waiting for a subscriber.
impl Drop for LiveServer {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// One advertised channel.
struct Channel {
    id: u64,
    schema_name: String,
    /// The schema as a FileDescriptorSet (base64 in the advertisement).
    schema: Vec<u8>,
}

/// A Foxglove WebSocket client.
struct Client {
    socket: WebSocket<TcpStream>,
    channels: BTreeMap<String, Channel>,
    /// subscription id → topic
    subscriptions: HashMap<u32, String>,
}

impl Client {
    /// Connects and reads until the six topics are advertised.
    fn connect(port: u16) -> Client {
        let stream = TcpStream::connect(("127.0.0.1", port)).unwrap();
        stream.set_read_timeout(Some(STEP_TIMEOUT)).unwrap();
        let mut request = format!("ws://127.0.0.1:{port}")
            .into_client_request()
            .unwrap();
        request
            .headers_mut()
            .insert("Sec-WebSocket-Protocol", "foxglove.sdk.v1".parse().unwrap());
        let (socket, response) = tungstenite::client(request, stream).unwrap();
        assert_eq!(
            response.headers()["Sec-WebSocket-Protocol"],
            "foxglove.sdk.v1"
        );
        let mut client = Client {
            socket,
            channels: BTreeMap::new(),
            subscriptions: HashMap::new(),
        };
        while client.channels.len() < 6 {
            let message = client.read("the advertisement of the six topics");
            let Message::Text(text) = message else {
                continue;
            };
            let message: Value = serde_json::from_str(&text).unwrap();
            if message["op"] != "advertise" {
                continue;
            }
            for channel in message["channels"].as_array().unwrap() {
                let schema = channel["schema"].as_str().unwrap();
                let schema = if channel["schemaName"] == "sensor_msgs/msg/JointState" {
                    // The plot topics: ROS 2 messages, the schema as text.
                    assert_eq!(channel["encoding"], "cdr", "{channel}");
                    assert_eq!(channel["schemaEncoding"], "ros2msg", "{channel}");
                    schema.as_bytes().to_vec()
                } else {
                    assert_eq!(channel["encoding"], "protobuf", "{channel}");
                    assert_eq!(channel["schemaEncoding"], "protobuf", "{channel}");
                    base64::engine::general_purpose::STANDARD
                        .decode(schema)
                        .expect("a protobuf schema is advertised in base64")
                };
                client.channels.insert(
                    channel["topic"].as_str().unwrap().to_string(),
                    Channel {
                        id: channel["id"].as_u64().unwrap(),
                        schema_name: channel["schemaName"].as_str().unwrap().to_string(),
                        schema,
                    },
                );
            }
        }
        client
    }

    fn read(&mut self, waiting_for: &str) -> Message {
        self.socket.read().unwrap_or_else(|e| {
            panic!("no message from the live server within {STEP_TIMEOUT:?} while waiting for {waiting_for}: {e}")
        })
    }

    fn subscribe(&mut self, topics: &[&str]) {
        let subscriptions: Vec<Value> = topics
            .iter()
            .map(|topic| {
                let id = self.subscriptions.len() as u32 + 1;
                self.subscriptions.insert(id, topic.to_string());
                json!({"id": id, "channelId": self.channels[*topic].id})
            })
            .collect();
        let message = json!({"op": "subscribe", "subscriptions": subscriptions});
        self.socket
            .send(Message::text(message.to_string()))
            .unwrap();
    }

    /// The next message data: (topic, log time ns, payload).
    fn next_message(&mut self, waiting_for: &str) -> (String, u64, Vec<u8>) {
        loop {
            let Message::Binary(data) = self.read(waiting_for) else {
                continue;
            };
            // Opcode 1 (message data), u32 subscription id, u64 log time, payload.
            if data.first() != Some(&1) {
                continue;
            }
            let subscription = u32::from_le_bytes(data[1..5].try_into().unwrap());
            let log_time = u64::from_le_bytes(data[5..13].try_into().unwrap());
            let topic = self.subscriptions[&subscription].clone();
            return (topic, log_time, data[13..].to_vec());
        }
    }

    /// Closes the connection (the server lingers while a client is connected).
    fn close(mut self) {
        self.socket.close(None).unwrap();
        while self.socket.read().is_ok() {}
    }
}

/// The recording's messages of `topic`: (log time ns, bytes).
fn recorded(mcap_path: &Path, topic: &str) -> Vec<(u64, Vec<u8>)> {
    let bytes = std::fs::read(mcap_path).unwrap();
    mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(Result::unwrap)
        .filter(|m| m.channel.topic == topic)
        .map(|m| (m.log_time, m.data.to_vec()))
        .collect()
}

/// Checks one live `/telemetry` message against facts independent of the encoder: it decodes
/// with the advertised schema, its time field is its log time, and the open-loop controller
/// applies `VOLTAGE_V` to every leg.
fn check_telemetry(channel: &Channel, log_time_ns: u64, payload: &[u8]) {
    let names: BTreeMap<u32, String> = telemetry_field_names(&channel.schema).into_iter().collect();
    let fields: BTreeMap<String, f64> = decode_doubles(payload)
        .into_iter()
        .map(|(number, value)| (names[&number].clone(), value))
        .collect();
    assert_eq!((fields["t"] * 1e9).round() as u64, log_time_ns);
    for leg in 1..=6 {
        assert_eq!(fields[&format!("voltage_{leg}")], VOLTAGE_V, "leg {leg}");
    }
}

fn decode(channel: &Channel, payload: &[u8]) -> DynamicMessage {
    let pool = DescriptorPool::decode(&channel.schema[..]).expect("a FileDescriptorSet");
    let descriptor = pool
        .get_message_by_name(&channel.schema_name)
        .unwrap_or_else(|| panic!("the schema defines {}", channel.schema_name));
    DynamicMessage::decode(descriptor, payload).expect("the message decodes with its schema")
}

#[test]
fn live_clients_get_the_recorded_messages_and_a_late_one_the_scene() {
    check_live_view("foxglove-live-sim", "sim");
}

/// The board case: the firmware in QEMU (needs `bash ci/build-firmware.sh qemu-an505` and
/// qemu-system-arm, like tests/hil.rs; `cargo test --test foxglove_live -- --include-ignored`).
#[test]
#[ignore = "needs the QEMU firmware build (ci/build-firmware.sh qemu-an505)"]
fn live_view_of_the_firmware_in_qemu() {
    check_live_view("foxglove-live-qemu", "qemu");
}

/// Received or recorded messages per topic: (log time ns, bytes).
type ByTopic = BTreeMap<String, Vec<(u64, Vec<u8>)>>;

fn count(messages: &ByTopic, topic: &str) -> usize {
    messages.get(topic).map_or(0, Vec::len)
}

/// Runs SCENARIO on `target` with `--foxglove-live` and checks what two clients receive.
fn check_live_view(test_name: &str, target: &str) {
    let dir = scratch_dir(test_name);
    let file = write_file(&dir, "live.yaml", SCENARIO);
    let out = dir.join("runs");
    let mut server = LiveServer::start(&[
        "--quiet",
        "--target",
        target,
        "--out",
        out.to_str().unwrap(),
        file.to_str().unwrap(),
    ]);

    let mut early = Client::connect(server.port);
    assert_eq!(
        early.channels["/telemetry"].schema_name,
        "stewart.Telemetry"
    );
    assert_eq!(
        early.channels["/tf"].schema_name,
        "foxglove.FrameTransforms"
    );
    assert_eq!(early.channels["/scene"].schema_name, "foxglove.SceneUpdate");
    // The run starts once a client subscribes.
    early.subscribe(&["/telemetry", "/tf"]);

    let mut live = ByTopic::new();
    let mut late = None;
    let mut late_scene = None;
    while count(&live, "/telemetry") < SAMPLES || count(&live, "/tf") < DISPLAY_SAMPLES {
        let (topic, log_time, payload) = early.next_message("all telemetry of the run");
        if topic == "/telemetry" {
            check_telemetry(&early.channels["/telemetry"], log_time, &payload);
        }
        live.entry(topic).or_default().push((log_time, payload));
        // A tenth into the run, a second client joins and asks for the scene only.
        if late.is_none() && count(&live, "/telemetry") == SAMPLES / 10 {
            let mut client = Client::connect(server.port);
            client.subscribe(&["/scene"]);
            let (topic, log_time, payload) = client.next_message("the scene, as a late joiner");
            assert_eq!(topic, "/scene");
            let scene = decode(&client.channels["/scene"], &payload);
            assert!(
                !scene
                    .get_field_by_name("entities")
                    .unwrap()
                    .as_list()
                    .unwrap()
                    .is_empty(),
                "the late joiner's scene has entities: {scene:?}"
            );
            late_scene = Some((log_time, payload));
            late = Some(client);
        }
    }
    early.close();
    late.expect("the late client joined").close();
    assert_eq!(server.wait(), Some(0));

    let mcap_path = out.join("live_check.mcap");
    let recorded_telemetry = recorded(&mcap_path, "/telemetry");
    assert_eq!(recorded_telemetry.len(), SAMPLES);
    assert_eq!(live["/telemetry"], recorded_telemetry);
    assert_eq!(live["/tf"].len(), DISPLAY_SAMPLES);
    assert_eq!(live["/tf"], recorded(&mcap_path, "/tf"));
    let late_scene = late_scene.unwrap();
    assert!(
        recorded(&mcap_path, "/scene").contains(&late_scene),
        "the late joiner's scene (t = {} ns) is one of the recording's",
        late_scene.0
    );
}
