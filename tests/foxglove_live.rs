//! `--foxglove-live`: a WebSocket client (speaking the Foxglove protocol as Foxglove does) sees
//! the three channels of the MCAP advertised with the same schemas, and receives, for its
//! subscription, exactly the `/telemetry` messages the MCAP recording of the same run holds —
//! same log times, same bytes — because both come from one encoder.

mod common;
use common::*;
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::net::TcpStream;
use std::time::{Duration, Instant};
use tungstenite::client::IntoClientRequest;
use tungstenite::{Message, WebSocket};

const SCENARIO: &str = "name: live_check\nduration_s: 0.2\ncontroller: {kind: open_loop, period_s: 0.005, source: constant, voltage_v: 1.0}\n";

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

fn connect(port: u16) -> WebSocket<tungstenite::stream::MaybeTlsStream<TcpStream>> {
    let deadline = Instant::now() + Duration::from_secs(30);
    loop {
        let mut request = format!("ws://127.0.0.1:{port}")
            .into_client_request()
            .unwrap();
        request
            .headers_mut()
            .insert("Sec-WebSocket-Protocol", "foxglove.sdk.v1".parse().unwrap());
        match tungstenite::connect(request) {
            Ok((socket, _)) => return socket,
            Err(e) if Instant::now() < deadline => {
                let _ = e;
                std::thread::sleep(Duration::from_millis(100));
            }
            Err(e) => panic!("cannot connect to the live server: {e}"),
        }
    }
}

#[test]

fn live_telemetry_equals_the_recorded_telemetry() {
    let dir = scratch_dir("foxglove-live");
    let file = write_file(&dir, "live.yaml", SCENARIO);
    let out = dir.join("runs");
    let port = free_port();
    let mut child = stewart_run()
        .args([
            "--quiet",
            &format!("--foxglove-live={port}"),
            "--out",
            out.to_str().unwrap(),
            file.to_str().unwrap(),
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::inherit())
        .spawn()
        .unwrap();

    let mut socket = connect(port);
    let mut channels: BTreeMap<String, Value> = BTreeMap::new();
    while channels.len() < 3 {
        if let Message::Text(text) = socket.read().unwrap() {
            let message: Value = serde_json::from_str(&text).unwrap();
            if message["op"] == "advertise" {
                for channel in message["channels"].as_array().unwrap() {
                    channels.insert(
                        channel["topic"].as_str().unwrap().to_string(),
                        channel.clone(),
                    );
                }
            }
        }
    }
    assert_eq!(channels["/telemetry"]["schemaName"], "stewart.Telemetry");
    assert_eq!(channels["/tf"]["schemaName"], "foxglove.FrameTransform");
    assert_eq!(channels["/scene"]["schemaName"], "foxglove.SceneUpdate");
    for channel in channels.values() {
        assert_eq!(channel["encoding"], "protobuf");
    }
    let subscribe = json!({
        "op": "subscribe",
        "subscriptions": [{"id": 7, "channelId": channels["/telemetry"]["id"]}],
    });
    socket.send(Message::text(subscribe.to_string())).unwrap();

    // 0.2 s at 5 ms: samples k = 0..=40.
    const SAMPLES: usize = 41;
    let mut live = Vec::new();
    let deadline = Instant::now() + Duration::from_secs(120);
    while live.len() < SAMPLES && Instant::now() < deadline {
        if let Message::Binary(data) = socket.read().unwrap() {
            if data.first() == Some(&1) {
                let subscription = u32::from_le_bytes(data[1..5].try_into().unwrap());
                assert_eq!(subscription, 7);
                let log_time = u64::from_le_bytes(data[5..13].try_into().unwrap());
                live.push((log_time, data[13..].to_vec()));
            }
        }
    }
    // Disconnecting lets the server, which lingers while a client is connected, end the run.
    socket.close(None).unwrap();
    while socket.read().is_ok() {}
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(0));

    let bytes = std::fs::read(out.join("live_check.mcap")).unwrap();
    let recorded: Vec<(u64, Vec<u8>)> = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(Result::unwrap)
        .filter(|m| m.channel.topic == "/telemetry")
        .map(|m| (m.log_time, m.data.to_vec()))
        .collect();
    assert_eq!(recorded.len(), SAMPLES);
    assert_eq!(live, recorded);
}
