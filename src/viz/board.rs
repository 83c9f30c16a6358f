//! The blueprint with stored view properties, and sending a recording.
//!
//! The Rust blueprint builder of Rerun 0.36 has no setters for view
//! properties (camera, background, grid, axis ranges, legend). The viewer
//! reads them from the blueprint store at `view/<view uuid>/<archetype short
//! name>` (`re_viewport_blueprint/src/view_properties.rs`,
//! `entity_path_for_view_property`; the Python builder logs them there too).
//! [`Board`] remembers each view's uuid and the properties wanted for it;
//! [`send`] lets the builder write its messages into a throwaway stream, logs
//! the properties into the same blueprint store (same store id, timeline
//! `blueprint` at 0) and sends both, then the activation command, on the real
//! recording. `tests/viz.rs` reads the properties back from the memory sink.

use anyhow::{Context, Result};
use rerun::blueprint::{Blueprint, BlueprintActivation, ContainerLike};
use rerun::external::re_log_types::BlueprintActivationCommand;
use rerun::log::LogMsg;

/// The application id of every gearscope recording (a blueprint applies to
/// recordings of the same application).
pub const APP: &str = "gearscope";

/// One stored property: its archetype's short name and its serialized components.
pub type Property = (String, Vec<rerun::SerializedComponentBatch>);

/// A blueprint property archetype as a [`Property`].
pub fn prop<A: rerun::Archetype + rerun::AsComponents>(a: &A) -> Property {
    (
        A::name().short_name().to_string(),
        a.as_serialized_batches(),
    )
}

/// The views of a blueprint with the properties to store for each.
#[derive(Default)]
pub struct Board {
    /// (view name, entity path of the view in the blueprint store, its properties).
    views: Vec<(String, String, Vec<Property>)>,
    /// Part of the name of the view whose tab opens first (`--show`).
    focus: Option<String>,
}

impl Board {
    pub fn new() -> Self {
        Self::default()
    }

    /// A board whose tabs open on the view named like `focus` (case-insensitive part).
    pub fn focused(focus: Option<&str>) -> Self {
        Self {
            focus: focus.map(str::to_lowercase),
            ..Self::default()
        }
    }

    /// Tabs of `children` opening on child `first` (unless the focused view
    /// is among them): it becomes the first tab (a container's path, which
    /// an active tab names, is private to the builder).
    pub fn tabs_opening(&self, mut children: Vec<ContainerLike>, first: usize) -> ContainerLike {
        if first > 0 && first < children.len() && self.focus_among(&children).is_none() {
            let c = children.remove(first);
            children.insert(0, c);
        }
        self.tabs(children)
    }

    /// The blueprint path of the focused view among `children`, if any.
    fn focus_among(&self, children: &[ContainerLike]) -> Option<String> {
        self.focus.as_ref().and_then(|f| {
            children.iter().find_map(|c| match c {
                ContainerLike::View(v) => {
                    let path = v.blueprint_path().to_string();
                    self.views
                        .iter()
                        .any(|(n, p, _)| *p == path && n.to_lowercase().contains(f.as_str()))
                        .then_some(path)
                }
                _ => None,
            })
        })
    }

    /// Tabs of `children`, the focused view's tab active when it is among them.
    pub fn tabs(&self, children: Vec<ContainerLike>) -> ContainerLike {
        let active = self.focus_among(&children);
        let tabs = rerun::blueprint::Tabs::new(children);
        match active {
            Some(p) => tabs.with_active_tab(p).into(),
            None => tabs.into(),
        }
    }

    /// Whether `name` is named like the focus (`--show`).
    pub fn is_focus(&self, name: &str) -> bool {
        self.focus
            .as_ref()
            .is_some_and(|f| name.to_lowercase().contains(f.as_str()))
    }

    /// Whether a view named like the focus was registered (none asked: true).
    pub fn focus_found(&self) -> bool {
        self.focus.as_ref().is_none_or(|f| {
            self.views
                .iter()
                .any(|(n, _, _)| n.to_lowercase().contains(f.as_str()))
        })
    }

    /// Register `view` (named `name`) with `props`; returns it ready for a container.
    pub fn view(
        &mut self,
        name: &str,
        view: impl Into<ContainerLike>,
        props: Vec<Property>,
    ) -> ContainerLike {
        let view = view.into();
        if let ContainerLike::View(v) = &view {
            self.views
                .push((name.to_string(), v.blueprint_path().to_string(), props));
        }
        view
    }

    /// Names of the views registered, in order.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.views.iter().map(|v| v.0.as_str())
    }
}

/// Send `blueprint` with the properties of `board` on `rec`, activated and
/// made the default of the application.
pub fn send_blueprint(
    rec: &rerun::RecordingStream,
    blueprint: &Blueprint,
    board: &Board,
) -> Result<()> {
    // The builder's own messages (a random blueprint store id).
    let (tmp, storage) = rerun::RecordingStreamBuilder::new(APP)
        .memory()
        .context("opening the blueprint stream")?;
    let activation = BlueprintActivation {
        make_active: true,
        make_default: true,
    };
    blueprint
        .send(&tmp, activation)
        .context("building the blueprint")?;
    tmp.flush_blocking().context("building the blueprint")?;
    let mut cmd: Option<BlueprintActivationCommand> = None;
    let mut msgs = Vec::new();
    for m in storage.take() {
        match m {
            LogMsg::BlueprintActivationCommand(c) => cmd = Some(c),
            m if m.store_id().kind() == rerun::StoreKind::Blueprint => msgs.push(m),
            _ => {}
        }
    }
    let cmd = cmd.context("the blueprint builder sent no activation")?;
    // The properties, in the same blueprint store.
    let (props, pstore) = rerun::RecordingStreamBuilder::new(APP)
        .recording_id(cmd.blueprint_id.recording_id().clone())
        .blueprint()
        .memory()
        .context("opening the blueprint stream")?;
    props.set_time_sequence("blueprint", 0);
    for (_, path, list) in &board.views {
        for (name, batches) in list {
            props
                .log_serialized_batches(format!("{path}/{name}"), false, batches.iter().cloned())
                .context("storing a view property")?;
        }
    }
    props.flush_blocking().context("storing view properties")?;
    msgs.extend(
        pstore
            .take()
            .into_iter()
            .filter(|m| matches!(m, LogMsg::ArrowMsg(id, _) if *id == cmd.blueprint_id)),
    );
    rec.send_blueprint(msgs, cmd);
    Ok(())
}

/// A dashboard's frame: side panels collapsed so the views have the
/// window, the time panel `time` (each recording keeps its scrubber), no
/// views added by the viewer's heuristics.
pub fn dashboard(root: impl Into<ContainerLike>, time: rerun::blueprint::TimePanel) -> Blueprint {
    use rerun::blueprint::components::PanelState;
    use rerun::blueprint::{BlueprintPanel, SelectionPanel};
    Blueprint::new(root)
        .with_blueprint_panel(BlueprintPanel::from_state(PanelState::Collapsed))
        .with_selection_panel(SelectionPanel::from_state(PanelState::Collapsed))
        .with_time_panel(time)
        .with_auto_views(false)
}

/// Where the recording goes.
#[derive(Debug, Clone)]
pub enum Sink {
    /// A `.rrd` file, written to a temporary name and renamed.
    File(std::path::PathBuf),
    /// Start a viewer (`rerun` on PATH) and stream to it.
    Spawn,
    /// Stream to a running viewer (default URL when `None`).
    Connect(Option<String>),
    /// Encode in memory and hand the bytes to the caller (who writes them
    /// with the command's other outputs as one set, [`crate::io::OutputSet`]).
    Memory(std::sync::Arc<std::sync::Mutex<Vec<u8>>>),
}

/// Whether an executable named `rerun` is on PATH.
fn viewer_on_path() -> bool {
    std::env::var_os("PATH")
        .is_some_and(|paths| std::env::split_paths(&paths).any(|d| d.join("rerun").is_file()))
}

/// Open a recording on `sink`, send the blueprint, fill it with `log` and
/// flush; a file is written to a temporary name and renamed, and removed if
/// anything fails.
pub fn send(
    blueprint: Blueprint,
    board: &Board,
    sink: &Sink,
    log: impl FnOnce(&rerun::RecordingStream) -> Result<()>,
) -> Result<()> {
    let builder = rerun::RecordingStreamBuilder::new(APP);
    let fill = |rec: rerun::RecordingStream| -> Result<()> {
        send_blueprint(&rec, &blueprint, board)?;
        log(&rec)?;
        rec.flush_blocking().context("flushing the recording")?;
        Ok(())
    };
    match sink {
        Sink::File(out) => {
            // Encode in memory, then write through the atomic writer, so a
            // write error (full disk) is seen and reported, and an interrupt
            // or failure never leaves a half file.
            let (rec, storage) = builder.memory().context("opening the recording")?;
            fill(rec)?;
            let bytes = storage.drain_as_bytes().context("encoding the recording")?;
            crate::io::write_bytes_atomic(out, &bytes)?;
        }
        Sink::Memory(out) => {
            let (rec, storage) = builder.memory().context("opening the recording")?;
            fill(rec)?;
            let bytes = storage.drain_as_bytes().context("encoding the recording")?;
            *out.lock().unwrap_or_else(|p| p.into_inner()) = bytes;
        }
        Sink::Spawn => {
            if !viewer_on_path() {
                anyhow::bail!(
                    "--spawn: no `rerun` viewer on PATH (install one with `pip install rerun-sdk==0.36.3`, or save a file with --out)"
                );
            }
            fill(builder.spawn().context("starting the viewer")?)?;
        }
        Sink::Connect(url) => {
            check_sink(sink)?;
            let rec = match url {
                Some(u) => builder.connect_grpc_opts(u.clone()),
                None => builder.connect_grpc(),
            }
            .context("connecting to the viewer")?;
            fill(rec)?;
        }
    }
    Ok(())
}

/// `--connect`: the URL is not a viewer's, or no viewer answers at it (bad
/// input: one line, exit code 2, before any work).
#[derive(Debug, thiserror::Error)]
pub enum NoViewer {
    #[error(
        "--connect {url:?}: not a viewer URL; allowed: rerun+http://HOST:PORT/proxy (default {DEFAULT_URL})"
    )]
    BadUrl { url: String },
    #[error(
        "--connect {url:?}: no viewer answers at {addr} ({why}, {secs} s); start one with `rerun`, or save a file with --out"
    )]
    NoAnswer {
        url: String,
        addr: String,
        why: String,
        secs: u64,
    },
}

/// The URL `--connect` uses without one (the SDK's default).
pub const DEFAULT_URL: &str = "rerun+http://127.0.0.1:9876/proxy";

/// Seconds a viewer has to accept the connection.
const CONNECT_TIMEOUT_S: u64 = 5;

/// The host and port of a viewer URL (`rerun+http://HOST:PORT/...`,
/// `rerun://HOST:PORT`, `http(s)://HOST[:PORT]`).
fn host_port(url: &str) -> Option<(String, u16)> {
    let (scheme, rest) = url.split_once("://")?;
    let default = match scheme {
        "rerun+http" | "rerun" => 9876,
        "rerun+https" | "https" => 443,
        "http" => 80,
        _ => return None,
    };
    let authority = rest.split('/').next()?;
    if authority.is_empty() || authority.contains(char::is_whitespace) {
        return None;
    }
    // `HOST:PORT`, `[V6]:PORT`, or a host alone (the scheme's port).
    let (host, port) = match authority.rsplit_once(':') {
        Some((h, p)) if !p.contains(']') => (h, p.parse().ok()?),
        _ => (authority, default),
    };
    let host = host.trim_matches(['[', ']']);
    (!host.is_empty()).then(|| (host.to_string(), port))
}

/// Before any work: a file sink or `--spawn` is checked elsewhere; a
/// `--connect` URL must parse and a viewer must accept a TCP connection
/// within [`CONNECT_TIMEOUT_S`] (the SDK would wait silently in its flush).
pub fn check_sink(sink: &Sink) -> Result<(), NoViewer> {
    let Sink::Connect(url) = sink else {
        return Ok(());
    };
    let url = url.as_deref().unwrap_or(DEFAULT_URL);
    let (host, port) = host_port(url).ok_or_else(|| NoViewer::BadUrl {
        url: url.to_string(),
    })?;
    let addr = format!("{host}:{port}");
    let no = |why: String| NoViewer::NoAnswer {
        url: url.to_string(),
        addr: addr.clone(),
        why,
        secs: CONNECT_TIMEOUT_S,
    };
    use std::net::ToSocketAddrs;
    let addrs: Vec<_> = (host.as_str(), port)
        .to_socket_addrs()
        .map_err(|e| no(format!("cannot resolve: {e}")))?
        .collect();
    let mut last = String::from("no address");
    for a in addrs {
        match std::net::TcpStream::connect_timeout(
            &a,
            std::time::Duration::from_secs(CONNECT_TIMEOUT_S),
        ) {
            Ok(_) => return Ok(()),
            Err(e) => last = e.to_string(),
        }
    }
    Err(no(last))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn viewer_urls_give_host_and_port_and_others_are_refused() {
        assert_eq!(host_port(DEFAULT_URL), Some(("127.0.0.1".into(), 9876)));
        assert_eq!(
            host_port("rerun+http://viewer:9000/proxy"),
            Some(("viewer".into(), 9000))
        );
        assert_eq!(
            host_port("rerun+https://example.org/proxy"),
            Some(("example.org".into(), 443))
        );
        assert_eq!(host_port("not a url"), None);
        assert_eq!(host_port("ftp://x:1/"), None);
        assert_eq!(host_port("rerun+http://:9876/proxy"), None);
        assert!(matches!(
            check_sink(&Sink::Connect(Some("not a url".into()))),
            Err(NoViewer::BadUrl { .. })
        ));
    }

    #[test]
    fn a_port_where_no_viewer_listens_is_refused_at_once() {
        // A port just freed: nothing listens there.
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap()
            .port();
        let e = check_sink(&Sink::Connect(Some(format!(
            "rerun+http://127.0.0.1:{port}/proxy"
        ))))
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("no viewer answers") && e.contains(&port.to_string()),
            "{e}"
        );
    }
}
