//! The view served live over Foxglove's WebSocket protocol (subprotocol
//! `foxglove.sdk.v1`, the SDK's successor of `foxglove.websocket.v1`) on
//! this machine, for the Foxglove app's "Open connection".

use super::build::{View, view_channels};
use foxglove::{Context, PartialMetadata, RawChannel, Schema, WebSocketServerHandle};
use std::sync::Arc;

/// The live server could not be started.
#[derive(Debug, thiserror::Error)]
pub enum LiveViewError {
    /// A channel could not be declared.
    #[error("Foxglove channel {topic}: {source}")]
    Channel {
        /// The topic.
        topic: &'static str,
        /// Why.
        source: foxglove::FoxgloveError,
    },
    /// The server could not be started (the port is taken?). Fix: pick
    /// another `--port`, or 0 for any free one.
    #[error("Foxglove WebSocket server on {host}:{port}: {source}")]
    Server {
        /// The host.
        host: String,
        /// The port asked for.
        port: u16,
        /// Why.
        source: foxglove::FoxgloveError,
    },
}

/// A Foxglove WebSocket server with the view's channels
/// ([`view_channels`]); messages go only to subscribed clients, and a
/// slow client loses messages, never the recorder.
pub struct LiveView {
    server: Option<WebSocketServerHandle>,
    channels: Vec<Arc<RawChannel>>,
    _context: Arc<Context>,
    port: u16,
}

impl std::fmt::Debug for LiveView {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LiveView")
            .field("port", &self.port)
            .finish_non_exhaustive()
    }
}

impl LiveView {
    /// Serve on `host:port` (port 0: any free port).
    ///
    /// # Errors
    ///
    /// [`LiveViewError`] if a channel cannot be declared or the server
    /// cannot bind.
    pub fn start(host: &str, port: u16) -> Result<Self, LiveViewError> {
        let context = Context::new();
        let mut channels = Vec::with_capacity(3);
        for c in view_channels() {
            let topic = c.topic;
            let ch = context
                .channel_builder(topic)
                .message_encoding(c.message_encoding)
                .schema(Schema::new(c.schema_name, c.schema_encoding, c.schema_data))
                .build_raw()
                .map_err(|source| LiveViewError::Channel { topic, source })?;
            channels.push(ch);
        }
        let server = context
            .websocket_server()
            .name("ssm record")
            .bind(host, port)
            .start_blocking()
            .map_err(|source| LiveViewError::Server {
                host: host.to_owned(),
                port,
                source,
            })?;
        let port = server.port();
        Ok(Self {
            server: Some(server),
            channels,
            _context: context,
            port,
        })
    }

    /// The port served on.
    pub fn port(&self) -> u16 {
        self.port
    }

    /// Send one command's view (to the clients subscribed), stamped
    /// `log_time` (ns).
    pub fn send(&self, view: &View, log_time: u64) {
        for (ch, data) in self.channels.iter().zip(view.parts()) {
            ch.log_with_meta(data, PartialMetadata::with_log_time(log_time));
        }
    }

    /// Stop the server (closing the clients' connections).
    pub fn stop(mut self) {
        if let Some(s) = self.server.take() {
            s.stop().wait_blocking();
        }
    }
}
