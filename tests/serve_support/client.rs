//! A small HTTP/1.1 client over a TCP stream, with Server-Sent Events and a WebSocket
//! frame or two: the default build takes no HTTP client crate (dev-dependencies cannot
//! sit behind the `serve` feature), and these requests need no more than this. Used by
//! tests/serve.rs and examples/serve_load.rs.

#![allow(dead_code)]

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::time::Duration;

pub struct Reply {
    pub status: u16,
    pub headers: String,
    pub body: Vec<u8>,
}

impl Reply {
    pub fn text(&self) -> String {
        String::from_utf8_lossy(&self.body).into_owned()
    }

    pub fn json(&self) -> serde_json::Value {
        serde_json::from_slice(&self.body)
            .unwrap_or_else(|e| panic!("not JSON ({e}): {}", self.text()))
    }
}

fn connect(addr: &str) -> TcpStream {
    let s = TcpStream::connect(addr).expect("connect");
    s.set_read_timeout(Some(Duration::from_secs(120)))
        .expect("timeout");
    s
}

/// Reads a response: status line, headers, then a body by Content-Length or chunked.
fn read_reply(s: TcpStream) -> Reply {
    let mut r = BufReader::new(s);
    let mut head = String::new();
    loop {
        let mut line = String::new();
        if r.read_line(&mut line).expect("read") == 0 || line == "\r\n" {
            break;
        }
        head.push_str(&line);
    }
    let status = head
        .split_whitespace()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    let lower = head.to_ascii_lowercase();
    let mut body = vec![];
    if let Some(n) = lower
        .lines()
        .find_map(|l| l.strip_prefix("content-length:"))
        .and_then(|v| v.trim().parse::<usize>().ok())
    {
        body.resize(n, 0);
        r.read_exact(&mut body).expect("body");
    } else if lower.contains("transfer-encoding: chunked") {
        loop {
            let mut size = String::new();
            r.read_line(&mut size).expect("chunk size");
            let n = usize::from_str_radix(size.trim(), 16).unwrap_or(0);
            let mut chunk = vec![0; n + 2];
            r.read_exact(&mut chunk).expect("chunk");
            if n == 0 {
                break;
            }
            body.extend_from_slice(&chunk[..n]);
        }
    }
    Reply {
        status,
        headers: head,
        body,
    }
}

pub fn request(addr: &str, method: &str, path: &str, headers: &str, body: &[u8]) -> Reply {
    let mut s = connect(addr);
    let head = format!(
        "{method} {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\nContent-Length: {}\r\n{headers}\r\n",
        body.len()
    );
    s.write_all(head.as_bytes()).expect("write");
    // A server may refuse a large body before reading it all.
    let _ = s.write_all(body);
    read_reply(s)
}

pub fn get(addr: &str, path: &str) -> Reply {
    request(addr, "GET", path, "", b"")
}

pub fn post(addr: &str, path: &str, json: &serde_json::Value) -> Reply {
    let body = json.to_string();
    request(
        addr,
        "POST",
        path,
        "Content-Type: application/json\r\n",
        body.as_bytes(),
    )
}

/// Reads Server-Sent Events from `path` until `done` (or the stream ends): (event, data).
pub fn events(addr: &str, path: &str) -> Vec<(String, serde_json::Value)> {
    let mut s = connect(addr);
    let head = format!("GET {path} HTTP/1.1\r\nHost: {addr}\r\nAccept: text/event-stream\r\n\r\n");
    s.write_all(head.as_bytes()).expect("write");
    let mut r = BufReader::new(s);
    let (mut out, mut event, mut in_body) = (vec![], String::new(), false);
    loop {
        let mut line = String::new();
        if r.read_line(&mut line).expect("read") == 0 {
            break;
        }
        let line = line.trim_end_matches(['\r', '\n']);
        if !in_body {
            in_body = line.is_empty();
            continue;
        }
        if let Some(e) = line.strip_prefix("event: ") {
            event = e.to_string();
        } else if let Some(d) = line.strip_prefix("data: ") {
            let v = serde_json::from_str(d).unwrap_or(serde_json::Value::Null);
            let done = event == "done";
            out.push((event.clone(), v));
            if done {
                break;
            }
        }
    }
    out
}

/// A WebSocket on `path`: the handshake's reply, and the stream when it upgraded.
pub fn websocket(addr: &str, path: &str, origin: Option<&str>) -> (u16, Option<TcpStream>) {
    let mut s = connect(addr);
    let origin = origin.map_or(String::new(), |o| format!("Origin: {o}\r\n"));
    let head = format!(
        "GET {path} HTTP/1.1\r\nHost: {addr}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n{origin}\r\n"
    );
    s.write_all(head.as_bytes()).expect("write");
    let mut head = vec![];
    let mut b = [0u8; 1];
    while !head.ends_with(b"\r\n\r\n") {
        if s.read(&mut b).expect("read") == 0 {
            break;
        }
        head.push(b[0]);
    }
    let text = String::from_utf8_lossy(&head);
    let status = text
        .split_whitespace()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    (status, (status == 101).then_some(s))
}

/// Sends one masked text frame.
pub fn ws_send(s: &mut TcpStream, text: &str) {
    let data = text.as_bytes();
    let mut f = vec![0x81u8];
    match data.len() {
        n if n < 126 => f.push(0x80 | n as u8),
        n => {
            f.push(0x80 | 126);
            f.extend_from_slice(&(n as u16).to_be_bytes());
        }
    }
    let mask = [0x12u8, 0x34, 0x56, 0x78];
    f.extend_from_slice(&mask);
    f.extend(data.iter().enumerate().map(|(i, b)| b ^ mask[i % 4]));
    s.write_all(&f).expect("ws write");
}

/// Reads one (unmasked, unfragmented) text frame from the server.
pub fn ws_recv(s: &mut TcpStream) -> serde_json::Value {
    let mut h = [0u8; 2];
    s.read_exact(&mut h).expect("ws header");
    let mut n = (h[1] & 0x7f) as usize;
    if n == 126 {
        let mut l = [0u8; 2];
        s.read_exact(&mut l).expect("len");
        n = u16::from_be_bytes(l) as usize;
    } else if n == 127 {
        let mut l = [0u8; 8];
        s.read_exact(&mut l).expect("len");
        n = u64::from_be_bytes(l) as usize;
    }
    let mut data = vec![0; n];
    s.read_exact(&mut data).expect("ws data");
    serde_json::from_slice(&data).unwrap_or(serde_json::Value::Null)
}

/// The next message of type `ty`, within 600 messages.
pub fn ws_next(s: &mut TcpStream, ty: &str) -> serde_json::Value {
    (0..600)
        .map(|_| ws_recv(s))
        .find(|m| m["type"] == ty)
        .unwrap_or_else(|| panic!("no {ty} message"))
}
