//! The live view (cargo feature `live`): a run served while it goes to Foxglove ("Open
//! connection → Foxglove WebSocket → ws://localhost:8765") by the foxglove crate's WebSocket
//! server, with the same topics, schemas and messages as its log, paced to wall time.
//!
//! A [`LiveServer`] is given to a [`Logger`](super::Logger) ([`Logger::live`](super::Logger::live)
//! for a view without a file, [`Logger::with_live`](super::Logger::with_live) beside one); every
//! message the logger writes is also published, stamped with the simulation time, and each step
//! waits until `t / speed` seconds of wall time have passed since the first one. The server
//! advertises the time capability and broadcasts the simulation time, so that Foxglove's clock
//! follows the run.
//!
//! No client can hold the run or the server hostage. Publishing never waits for a client: each
//! client has a queue of at most [`LiveSettings::backlog`] messages (the foxglove crate's message
//! backlog), and when a client does not read — a backgrounded browser tab — the oldest messages
//! queued for it are dropped to make room, so that a client costs at most about `backlog` × 0.3 kB
//! (about 5 MB at the default) and the run keeps its pace. When the server stops, a reading client
//! gets what is queued for it ([`DRAIN`]), then every client is asked to close; one that has not
//! closed [`CLOSE_TIMEOUT`] later (it stopped reading) is cut off, what was queued for it dropped,
//! and counted ([`LiveServer::stop`] returns the count). The whole stop takes at most
//! `DRAIN + CLOSE_TIMEOUT`, whatever the clients do. The protocol has no acknowledgements: which
//! messages a lagging client lost is not known to the server.

use super::LogError;
use super::channels::{CHANNELS, SCENE_BASE, describe};
use foxglove::websocket::{Capability, ChannelView, Client, ServerListener};
use foxglove::{ChannelBuilder, Context, PartialMetadata, RawChannel, Schema, WebSocketServer};
use std::sync::Arc;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::task::{Wake, Waker};
use std::time::{Duration, Instant};

/// How long a stopping server lets the reading clients take what is queued for them before it
/// asks them to close (only when a client is connected).
pub const DRAIN: Duration = Duration::from_millis(300);

/// How long a stopping server waits for its clients to close before it cuts off the ones that
/// have not (they stopped reading).
pub const CLOSE_TIMEOUT: Duration = Duration::from_millis(200);

/// Where and how fast a live view is served.
///
/// ```
/// let s = rpr3_core::log::LiveSettings::default();
/// assert_eq!((s.host.as_str(), s.port, s.speed), ("127.0.0.1", 8765, 1.0));
/// assert_eq!(s.backlog, 16384);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct LiveSettings {
    /// The address to listen on (default `127.0.0.1`; `0.0.0.0` for other machines).
    pub host: String,
    /// The port (default 8765, Foxglove's default; 0 picks a free one).
    pub port: u16,
    /// Simulated seconds per wall-clock second (default 1: real time). `f64::INFINITY` does not
    /// wait at all.
    pub speed: f64,
    /// Messages queued for a client at most (default 16384: about 3 s of a run at 1 ms steps,
    /// about 5 MB); when a client falls this far behind, its oldest queued messages are dropped.
    pub backlog: usize,
}

impl Default for LiveSettings {
    fn default() -> Self {
        Self {
            host: "127.0.0.1".into(),
            port: 8765,
            speed: 1.0,
            backlog: 1 << 14,
        }
    }
}

/// Counts the subscriptions, and notes a new subscriber to the base (sent once per run).
#[derive(Default)]
struct Watch {
    subscriptions: AtomicU64,
    /// Nanoseconds since `created` of the last subscription.
    last: AtomicU64,
    base_wanted: AtomicBool,
    created: Mutex<Option<Instant>>,
    /// Clients connected now.
    connected: AtomicUsize,
}

impl Watch {
    fn now(&self) -> u64 {
        let mut c = self.created.lock().unwrap_or_else(|e| e.into_inner());
        c.get_or_insert_with(Instant::now).elapsed().as_nanos() as u64
    }
}

impl ServerListener for Watch {
    fn on_client_connect(&self) {
        self.connected.fetch_add(1, Ordering::SeqCst);
    }

    fn on_client_disconnect(&self) {
        self.connected.fetch_sub(1, Ordering::SeqCst);
    }

    fn on_subscribe(&self, _client: Client, channel: ChannelView) {
        self.subscriptions.fetch_add(1, Ordering::SeqCst);
        self.last.store(self.now(), Ordering::SeqCst);
        if channel.topic() == CHANNELS[SCENE_BASE].topic {
            self.base_wanted.store(true, Ordering::SeqCst);
        }
    }
}

/// A WebSocket server that serves a run live (see the [module docs](self)).
pub struct LiveServer {
    handle: Option<foxglove::WebSocketServerHandle>,
    channels: Vec<Arc<RawChannel>>,
    watch: Arc<Watch>,
    speed: f64,
    host: String,
    /// Wall clock and simulation time of the first step.
    start: Option<(Instant, u64)>,
    /// The base, kept to send again to a client that subscribes to it later.
    base: Option<(u64, Vec<u8>)>,
    _ctx: Arc<Context>,
}

impl std::fmt::Debug for LiveServer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LiveServer")
            .field("url", &self.url())
            .field("speed", &self.speed)
            .finish()
    }
}

fn live_err(e: impl std::fmt::Display) -> LogError {
    LogError::Live(e.to_string())
}

impl LiveServer {
    /// Start serving on `settings.host:settings.port`, every channel advertised. Errors:
    /// [`LogError::InvalidSettings`] for a speed that is not > 0 or a backlog of 0,
    /// [`LogError::Live`] when the server cannot start (the port is taken).
    pub fn start(settings: &LiveSettings) -> Result<Self, LogError> {
        if settings.speed.is_nan() || settings.speed <= 0.0 {
            return Err(LogError::InvalidSettings {
                setting: "speed",
                reason: format!("must be > 0, got {}", settings.speed),
            });
        }
        if settings.backlog == 0 {
            return Err(LogError::InvalidSettings {
                setting: "backlog",
                reason: "must be > 0 messages, got 0".into(),
            });
        }
        let ctx = Context::new();
        let mut channels = Vec::with_capacity(CHANNELS.len());
        for c in 0..CHANNELS.len() {
            let d = describe(c);
            let ch = ChannelBuilder::new(d.topic)
                .message_encoding(d.message_encoding)
                .schema(Schema::new(d.schema_name, d.schema_encoding, d.schema))
                .context(&ctx)
                .build_raw()
                .map_err(live_err)?;
            channels.push(ch);
        }
        let watch = Arc::new(Watch::default());
        watch.now();
        let handle = WebSocketServer::new()
            .name(format!("rpr3 {}", env!("CARGO_PKG_VERSION")))
            .bind(settings.host.clone(), settings.port)
            .capabilities([Capability::Time])
            .message_backlog_size(settings.backlog)
            .listener(watch.clone())
            .context(&ctx)
            .start_blocking()
            .map_err(live_err)?;
        Ok(Self {
            handle: Some(handle),
            channels,
            watch,
            speed: settings.speed,
            host: settings.host.clone(),
            start: None,
            base: None,
            _ctx: ctx,
        })
    }

    /// The port served on.
    pub fn port(&self) -> u16 {
        self.handle.as_ref().map(|h| h.port()).unwrap_or(0)
    }

    /// The address to open in Foxglove, `ws://host:port`.
    pub fn url(&self) -> String {
        let host = match self.host.as_str() {
            "0.0.0.0" | "::" => "localhost",
            h => h,
        };
        format!("ws://{host}:{}", self.port())
    }

    /// Simulated seconds per wall-clock second.
    pub fn speed(&self) -> f64 {
        self.speed
    }

    /// Clients connected now.
    pub fn clients(&self) -> usize {
        self.watch.connected.load(Ordering::SeqCst)
    }

    /// Subscriptions received so far, over all clients.
    pub fn subscriptions(&self) -> u64 {
        self.watch.subscriptions.load(Ordering::SeqCst)
    }

    /// How long a caller waits for a client by default ([`LiveServer::wait_for_client`]'s
    /// `timeout`: 60 s).
    ///
    /// ```
    /// use rpr3_core::log::LiveServer;
    /// assert_eq!(LiveServer::CLIENT_TIMEOUT.as_secs_f64(), 60.0);
    /// assert_eq!(LiveServer::CLIENT_SETTLE.as_secs_f64(), 0.5);
    /// ```
    pub const CLIENT_TIMEOUT: Duration = Duration::from_secs(60);
    /// The quiet time after a client's first subscription by default
    /// ([`LiveServer::wait_for_client`]'s `settle`: 0.5 s).
    pub const CLIENT_SETTLE: Duration = Duration::from_millis(500);

    /// Wait until a client has subscribed and then made no new subscription for `settle` (a
    /// client subscribes to its topics one after the other), or until `timeout`. Returns whether
    /// a client subscribed.
    pub fn wait_for_client(&self, timeout: Duration, settle: Duration) -> bool {
        let t0 = Instant::now();
        loop {
            if self.subscriptions() > 0 {
                let since = self.watch.now() - self.watch.last.load(Ordering::SeqCst);
                if since >= settle.as_nanos() as u64 {
                    return true;
                }
            }
            if t0.elapsed() >= timeout {
                return self.subscriptions() > 0;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// Start the run's clock over (the next step is the first).
    pub fn restart(&mut self) {
        self.start = None;
        self.base = None;
    }

    /// Publish one message of channel `c` at simulation time `ns`.
    pub(crate) fn publish(&mut self, c: usize, ns: u64, data: &[u8]) {
        if c == SCENE_BASE {
            self.base = Some((ns, data.to_vec()));
            self.watch.base_wanted.store(false, Ordering::SeqCst);
        }
        self.channels[c].log_with_meta(data, PartialMetadata::with_log_time(ns));
    }

    /// The end of a step at simulation time `ns`: the base again for a client that subscribed
    /// to it since it was sent, the time broadcast, and the wait until wall time catches up.
    pub(crate) fn end_step(&mut self, ns: u64) {
        if self.watch.base_wanted.swap(false, Ordering::SeqCst) {
            if let Some((t, data)) = &self.base {
                self.channels[SCENE_BASE].log_with_meta(data, PartialMetadata::with_log_time(*t));
            }
        }
        if let Some(h) = &self.handle {
            h.broadcast_time(ns);
        }
        let (wall0, sim0) = *self.start.get_or_insert((Instant::now(), ns));
        if self.speed.is_finite() {
            let due = (ns.saturating_sub(sim0) as f64 * 1e-9) / self.speed;
            let elapsed = wall0.elapsed().as_secs_f64();
            if due > elapsed {
                std::thread::sleep(Duration::from_secs_f64((due - elapsed).min(3600.0)));
            }
        }
    }

    /// Stop serving, in at most [`DRAIN`] + [`CLOSE_TIMEOUT`] whatever the clients do: the
    /// reading clients get what is queued for them, then every client is asked to close, and the
    /// ones that have not closed `CLOSE_TIMEOUT` later (they stopped reading) are cut off, what
    /// was queued for them dropped. Returns how many were cut off.
    pub fn stop(mut self) -> usize {
        self.shutdown()
    }

    fn shutdown(&mut self) -> usize {
        let Some(h) = self.handle.take() else {
            return 0;
        };
        if self.clients() > 0 {
            std::thread::sleep(DRAIN);
        }
        // The crate's shutdown asks each client to close and waits for all of them; a client
        // that stopped reading never lets its close go out, so the wait is bounded, and dropping
        // the unfinished wait (the crate's shutdown handle) aborts the clients' tasks, which
        // closes their sockets.
        let closing = h.stop();
        if block_on_timeout(closing.wait(), CLOSE_TIMEOUT) {
            0
        } else {
            self.clients()
        }
    }
}

/// Poll `fut` on this thread until it completes (true) or `timeout` has passed (false: the
/// future is dropped unfinished). A minimal executor for the crate's shutdown future, whose
/// tokio join handles may be polled from any thread.
fn block_on_timeout<F: Future>(fut: F, timeout: Duration) -> bool {
    struct Unpark(std::thread::Thread);
    impl Wake for Unpark {
        fn wake(self: Arc<Self>) {
            self.0.unpark();
        }
    }
    let waker = Waker::from(Arc::new(Unpark(std::thread::current())));
    let mut cx = std::task::Context::from_waker(&waker);
    let mut fut = std::pin::pin!(fut);
    let deadline = Instant::now() + timeout;
    loop {
        if fut.as_mut().poll(&mut cx).is_ready() {
            return true;
        }
        let now = Instant::now();
        if now >= deadline {
            return false;
        }
        std::thread::park_timeout(deadline - now);
    }
}

impl Drop for LiveServer {
    fn drop(&mut self) {
        self.shutdown();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::{BufRead, BufReader, Write};
    use std::net::TcpStream;

    #[test]
    fn a_backlog_of_zero_is_refused() {
        let s = LiveSettings {
            port: 0,
            backlog: 0,
            ..Default::default()
        };
        let e = LiveServer::start(&s).unwrap_err();
        assert!(e.to_string().contains("backlog"), "{e}");
    }

    /// A WebSocket client by hand over a std socket: the handshake, one subscription (a masked
    /// text frame), then nothing read again.
    fn stalled_client(port: u16, channel: u64) -> TcpStream {
        let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
        write!(
            s,
            "GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n\
             Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\
             Sec-WebSocket-Protocol: foxglove.sdk.v1\r\n\r\n"
        )
        .unwrap();
        let mut r = BufReader::new(s.try_clone().unwrap());
        let mut line = String::new();
        r.read_line(&mut line).unwrap();
        assert!(line.starts_with("HTTP/1.1 101"), "{line}");
        while line != "\r\n" {
            line.clear();
            r.read_line(&mut line).unwrap();
        }
        let msg =
            format!(r#"{{"op":"subscribe","subscriptions":[{{"id":1,"channelId":{channel}}}]}}"#);
        let mut frame = vec![0x81, 0x80 | msg.len() as u8, 0, 0, 0, 0];
        frame.extend_from_slice(msg.as_bytes());
        s.write_all(&frame).unwrap();
        s
    }

    #[test]
    fn a_client_that_stops_reading_holds_neither_the_run_nor_the_stop() {
        let mut server = LiveServer::start(&LiveSettings {
            port: 0,
            speed: f64::INFINITY,
            // More than the steps: the crate's own cut-off (its queue of time messages full) does
            // not come first.
            backlog: 1024,
            ..Default::default()
        })
        .unwrap();
        let _client = stalled_client(server.port(), u64::from(server.channels[0].id()));
        assert!(server.wait_for_client(Duration::from_secs(10), Duration::from_millis(100)));
        assert_eq!(server.clients(), 1);
        // 40 MB, far more than the sockets buffer: publishing does not wait for the client,
        // whose poller is then blocked on a full socket.
        let data = vec![b'x'; 1 << 16];
        let t0 = Instant::now();
        for i in 0..640u64 {
            server.publish(0, i * 1_000_000, &data);
            server.end_step(i * 1_000_000);
        }
        assert!(t0.elapsed() < Duration::from_secs(5), "{:?}", t0.elapsed());
        let t0 = Instant::now();
        assert_eq!(server.stop(), 1);
        let took = t0.elapsed();
        assert!(
            took < DRAIN + CLOSE_TIMEOUT + Duration::from_millis(300),
            "{took:?}"
        );
    }
}
