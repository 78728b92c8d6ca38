//! `swarm bench run --observed live`'s viewer: a client of the live view speaking the
//! Foxglove WebSocket protocol as Foxglove does, subscribed to every channel advertised,
//! reading every message until the server goes.

use std::net::{SocketAddr, TcpStream};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use tungstenite::client::IntoClientRequest;
use tungstenite::stream::MaybeTlsStream;
use tungstenite::{Message, WebSocket};

/// What a viewer received.
#[derive(Debug, Default)]
pub struct Seen {
    pub messages: u64,
    pub bytes: u64,
}

/// A viewer running on a thread of its own.
pub struct Viewer {
    stop: Arc<AtomicBool>,
    thread: JoinHandle<Seen>,
}

/// How long a viewer tries to connect (the run's referee starts the server).
const CONNECT_FOR: Duration = Duration::from_secs(60);

/// How long a read may wait before the viewer looks whether it should stop.
const READ_WAIT: Duration = Duration::from_millis(200);

impl Viewer {
    /// Starts a viewer of the live view at `address`, connecting as soon as it is served.
    pub fn attach(address: SocketAddr) -> Viewer {
        let stop = Arc::new(AtomicBool::new(false));
        let stopped = stop.clone();
        let thread = std::thread::spawn(move || watch(address, &stopped));
        Viewer { stop, thread }
    }

    /// Stops the viewer (if the server has not ended it) and says what it received.
    pub fn finish(self) -> Seen {
        self.stop.store(true, Ordering::Relaxed);
        self.thread.join().unwrap_or_default()
    }
}

fn connect(address: SocketAddr, stop: &AtomicBool) -> Option<WebSocket<MaybeTlsStream<TcpStream>>> {
    let until = Instant::now() + CONNECT_FOR;
    while Instant::now() < until && !stop.load(Ordering::Relaxed) {
        let mut request = format!("ws://{address}").into_client_request().ok()?;
        request
            .headers_mut()
            .insert("Sec-WebSocket-Protocol", "foxglove.sdk.v1".parse().ok()?);
        if let Ok((socket, _)) = tungstenite::connect(request) {
            return Some(socket);
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    None
}

fn watch(address: SocketAddr, stop: &AtomicBool) -> Seen {
    let mut seen = Seen::default();
    let Some(mut socket) = connect(address, stop) else {
        return seen;
    };
    if let MaybeTlsStream::Plain(tcp) = socket.get_ref() {
        let _ = tcp.set_read_timeout(Some(READ_WAIT));
    }
    let mut subscriptions = 0u32;
    loop {
        match socket.read() {
            Ok(Message::Text(text)) => {
                let Ok(message) = serde_json::from_str::<serde_json::Value>(&text) else {
                    continue;
                };
                if message["op"] != "advertise" {
                    continue;
                }
                let channels = message["channels"].as_array().cloned().unwrap_or_default();
                let subscribe: Vec<serde_json::Value> = channels
                    .iter()
                    .filter_map(|c| c["id"].as_u64())
                    .map(|id| {
                        subscriptions += 1;
                        serde_json::json!({"id": subscriptions, "channelId": id})
                    })
                    .collect();
                let request = serde_json::json!({"op": "subscribe", "subscriptions": subscribe});
                if socket.send(Message::text(request.to_string())).is_err() {
                    break;
                }
            }
            Ok(Message::Binary(data)) => {
                seen.messages += 1;
                seen.bytes += data.len() as u64;
            }
            Ok(Message::Close(_)) => break,
            Ok(_) => {}
            Err(tungstenite::Error::Io(e))
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) =>
            {
                if stop.load(Ordering::Relaxed) {
                    break;
                }
            }
            Err(_) => break,
        }
    }
    seen
}
