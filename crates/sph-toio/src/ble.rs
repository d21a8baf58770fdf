//! Bluetooth LE link to real cubes through btleplug 0.13 (BlueZ over D-Bus on Linux; feature
//! `ble`). No btleplug type appears in this module's API.
//!
//! - [`BleCentral::new`] opens the first Bluetooth adapter, or fails with
//!   [`ToioError::NoAdapter`] saying why (no system D-Bus, no BlueZ, no adapter).
//! - [`BleCentral::scan`] lists cubes: devices whose advertisement lists the toio service
//!   UUID. BlueZ merges scan filters across D-Bus clients, so the service is checked here
//!   again, and only devices heard during this scan count (BlueZ also remembers old ones).
//! - [`BleCentral::connect`] connects, checks the toio service is there, subscribes (ID,
//!   sensor and motor by default), writes the setup commands, and returns a [`BleCube`].
//! - A [`BleCube`] paces its writes (45 ms by default), reports a dropped link once as
//!   [`LinkError::Disconnected`] from [`CubeLink::next_notification`], and reconnects in the
//!   background, restoring subscriptions and setup (the cube forgets its configuration on
//!   disconnect).
//!
//! Running needs the system D-Bus, `bluetoothd` and an adapter; building needs only a C
//! compiler: on Linux libdbus is compiled from the sources `libdbus-sys` bundles (no
//! `libdbus-1-dev`, no `pkg-config`).

use alloc::format;
use alloc::string::{String, ToString};
use alloc::sync::Arc;
use alloc::vec;
use alloc::vec::Vec;
use core::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use core::time::Duration;
use std::sync::Mutex;

use btleplug::api::{
    Central as _, CentralEvent, CharPropFlags, Manager as _, Peripheral as _, ScanFilter, WriteType,
};
use btleplug::platform::{Adapter, Manager, Peripheral, PeripheralId};
use futures::StreamExt as _;
use tokio::sync::mpsc;
use uuid::Uuid;

use crate::ToioError;
use crate::link::{CubeLink, DEFAULT_WRITE_INTERVAL, LinkError, Pacer, RawNotification};
use crate::protocol::{Characteristic, CubeCommand, SERVICE_UUID, WriteMode};

const SERVICE: Uuid = Uuid::from_u128(SERVICE_UUID);

/// How long adapter discovery may take before it counts as "no adapter".
const ADAPTER_TIMEOUT: Duration = Duration::from_secs(5);

/// How often a connected cube's link state is polled, besides the adapter's events.
const LINK_POLL_INTERVAL: Duration = Duration::from_secs(1);

fn bt(e: btleplug::Error) -> ToioError {
    ToioError::Bluetooth(e.to_string())
}

fn transport(e: btleplug::Error) -> LinkError {
    match e {
        btleplug::Error::NotConnected => LinkError::Disconnected,
        btleplug::Error::TimedOut(d) => LinkError::Timeout(d),
        other => LinkError::Transport(other.to_string()),
    }
}

/// What to look for when scanning.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ScanOptions {
    /// How long to scan at most (default 5 s).
    pub timeout: Duration,
    /// Stop as soon as this many cubes are found.
    pub max_cubes: Option<usize>,
    /// Only cubes whose advertised name contains this (e.g. the `a1B` of `toio-a1B`).
    pub name_contains: Option<String>,
}

impl Default for ScanOptions {
    fn default() -> Self {
        ScanOptions { timeout: Duration::from_secs(5), max_cubes: None, name_contains: None }
    }
}

/// A cube found by a scan.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CubeInfo {
    /// Advertised name: `toio-XXX` (v2.4.0+) or `toio Core Cube-XXX` (older).
    pub name: Option<String>,
    /// Bluetooth address as text (on macOS, a placeholder: CoreBluetooth hides addresses).
    pub address: String,
    /// Signal strength at the scan, dBm.
    pub rssi: Option<i16>,
    id: PeripheralId,
}

/// When and how often to reconnect a dropped cube.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReconnectPolicy {
    /// Give up after this many attempts (`None`: never give up).
    pub max_attempts: Option<u32>,
    /// Wait before the first attempt; doubled after each failure.
    pub initial_backoff: Duration,
    /// The longest wait between attempts.
    pub max_backoff: Duration,
}

impl Default for ReconnectPolicy {
    fn default() -> Self {
        ReconnectPolicy {
            max_attempts: None,
            initial_backoff: Duration::from_millis(500),
            max_backoff: Duration::from_secs(5),
        }
    }
}

/// How to connect to a cube.
#[derive(Debug, Clone, PartialEq)]
pub struct ConnectOptions {
    /// Timeout of the connection and of service discovery, each (default 30 s; BlueZ may
    /// take long to resolve services).
    pub connect_timeout: Duration,
    /// Minimum spacing of writes to the cube (default 45 ms, as the Unity SDK).
    pub write_interval: Duration,
    /// Characteristics to subscribe to (default ID, sensor, motor).
    pub subscriptions: Vec<Characteristic>,
    /// Commands written after every (re)connection, e.g. ID notification settings or
    /// enabling motor speed information.
    pub setup: Vec<CubeCommand>,
    /// Reconnection after a drop.
    pub reconnect: ReconnectPolicy,
    /// Notifications buffered per cube; when full, new ones are dropped and counted.
    pub buffer: usize,
}

impl Default for ConnectOptions {
    fn default() -> Self {
        ConnectOptions {
            connect_timeout: Duration::from_secs(30),
            write_interval: DEFAULT_WRITE_INTERVAL,
            subscriptions: vec![Characteristic::Id, Characteristic::Sensor, Characteristic::Motor],
            setup: Vec::new(),
            reconnect: ReconnectPolicy::default(),
            buffer: 256,
        }
    }
}

/// The Bluetooth adapter, ready to scan and connect.
#[derive(Debug, Clone)]
pub struct BleCentral {
    adapter: Adapter,
}

impl BleCentral {
    /// Open the first Bluetooth adapter.
    ///
    /// # Errors
    /// [`ToioError::NoAdapter`] when the system D-Bus or BlueZ cannot be reached or no
    /// adapter is present.
    pub async fn new() -> Result<BleCentral, ToioError> {
        let no = |reason: String| ToioError::NoAdapter { reason };
        let manager = tokio::time::timeout(ADAPTER_TIMEOUT, Manager::new())
            .await
            .map_err(|_| no("timed out talking to the Bluetooth stack".to_string()))?
            .map_err(|e| {
                no(format!("cannot reach the Bluetooth stack (BlueZ over the system D-Bus on Linux): {e}"))
            })?;
        let adapters = tokio::time::timeout(ADAPTER_TIMEOUT, manager.adapters())
            .await
            .map_err(|_| no("timed out listing Bluetooth adapters".to_string()))?
            .map_err(|e| no(format!("cannot list Bluetooth adapters (is bluetoothd running?): {e}")))?;
        let adapter = adapters
            .into_iter()
            .next()
            .ok_or_else(|| no("the system has no Bluetooth adapter".to_string()))?;
        Ok(BleCentral { adapter })
    }

    /// Platform-specific description of the adapter (for logs).
    ///
    /// # Errors
    /// [`ToioError::Bluetooth`] if the adapter cannot be queried.
    pub async fn adapter_info(&self) -> Result<String, ToioError> {
        self.adapter.adapter_info().await.map_err(bt)
    }

    /// Scan for cubes, strongest signal first.
    ///
    /// # Errors
    /// [`ToioError::Bluetooth`] if scanning fails.
    pub async fn scan(&self, options: &ScanOptions) -> Result<Vec<CubeInfo>, ToioError> {
        let mut events = self.adapter.events().await.map_err(bt)?;
        self.adapter.start_scan(ScanFilter { services: vec![SERVICE] }).await.map_err(bt)?;
        let deadline = tokio::time::Instant::now() + options.timeout;
        let mut found: Vec<CubeInfo> = Vec::new();
        loop {
            let event = match tokio::time::timeout_at(deadline, events.next()).await {
                Ok(Some(e)) => e,
                Ok(None) | Err(_) => break,
            };
            let id = match event {
                CentralEvent::DeviceDiscovered(id)
                | CentralEvent::DeviceUpdated(id)
                | CentralEvent::ServicesAdvertisement { id, .. }
                | CentralEvent::ServiceDataAdvertisement { id, .. }
                | CentralEvent::ManufacturerDataAdvertisement { id, .. }
                | CentralEvent::RssiUpdate { id, .. } => id,
                _ => continue,
            };
            if let Some(info) = self.inspect(&id, options).await {
                match found.iter_mut().find(|c| c.id == info.id) {
                    Some(c) => *c = info,
                    None => found.push(info),
                }
                if options.max_cubes.is_some_and(|n| found.len() >= n) {
                    break;
                }
            }
        }
        let _ = self.adapter.stop_scan().await;
        found.sort_by(|a, b| b.rssi.unwrap_or(i16::MIN).cmp(&a.rssi.unwrap_or(i16::MIN)));
        Ok(found)
    }

    /// A cube if `id` advertises the toio service (and matches the name filter).
    async fn inspect(&self, id: &PeripheralId, options: &ScanOptions) -> Option<CubeInfo> {
        let p = self.adapter.peripheral(id).await.ok()?;
        let props = p.properties().await.ok()??;
        if !props.services.contains(&SERVICE) {
            return None;
        }
        let name = props.local_name.clone().or_else(|| props.advertisement_name.clone());
        if let Some(want) = &options.name_contains
            && !name.as_deref().is_some_and(|n| n.contains(want.as_str()))
        {
            return None;
        }
        Some(CubeInfo { name, address: props.address.to_string(), rssi: props.rssi, id: id.clone() })
    }

    /// Connect to one cube found by [`BleCentral::scan`].
    ///
    /// # Errors
    /// [`ToioError::Link`] if connecting, discovery, subscribing or setup fails, or the device
    /// does not expose the toio service.
    pub async fn connect(&self, cube: &CubeInfo, options: &ConnectOptions) -> Result<BleCube, ToioError> {
        let peripheral = self.adapter.peripheral(&cube.id).await.map_err(bt)?;
        let shared = Arc::new(Shared {
            connected: AtomicBool::new(false),
            subscriptions: Mutex::new(options.subscriptions.clone()),
            setup: options.setup.clone(),
            dropped: AtomicU64::new(0),
        });
        // Listen for disconnections before connecting, so none is missed.
        let central_events = self.adapter.events().await.map_err(bt)?;
        // And for notifications before subscribing, so the first ones are not lost.
        let notes = peripheral.notifications().await.map_err(bt)?;
        open(&peripheral, &shared, options).await?;
        shared.connected.store(true, Ordering::SeqCst);
        let (tx, rx) = mpsc::channel(options.buffer.max(1));
        let task = tokio::spawn(supervise(
            peripheral.clone(),
            shared.clone(),
            options.clone(),
            tx,
            central_events,
            notes,
        ));
        Ok(BleCube {
            info: cube.clone(),
            peripheral,
            shared,
            rx,
            pacer: Pacer::new(options.write_interval),
            task,
        })
    }

    /// Connect to several cubes, one after the other (BlueZ handles one connection attempt
    /// at a time more reliably).
    ///
    /// # Errors
    /// The first failure; cubes already connected are disconnected when dropped.
    pub async fn connect_all(
        &self,
        cubes: &[CubeInfo],
        options: &ConnectOptions,
    ) -> Result<Vec<BleCube>, ToioError> {
        let mut out = Vec::with_capacity(cubes.len());
        for c in cubes {
            out.push(self.connect(c, options).await?);
        }
        Ok(out)
    }

    /// Scan until `n` cubes are found (or the scan times out), then connect to them.
    ///
    /// # Errors
    /// [`ToioError::NotEnoughCubes`] if fewer than `n` were found, else as
    /// [`BleCentral::connect_all`].
    pub async fn connect_nearest(
        &self,
        n: usize,
        scan: &ScanOptions,
        options: &ConnectOptions,
    ) -> Result<Vec<BleCube>, ToioError> {
        let scan = ScanOptions { max_cubes: Some(n), ..scan.clone() };
        let found = self.scan(&scan).await?;
        if found.len() < n {
            return Err(ToioError::NotEnoughCubes { found: found.len(), wanted: n });
        }
        self.connect_all(&found[..n], options).await
    }
}

#[derive(Debug)]
struct Shared {
    connected: AtomicBool,
    subscriptions: Mutex<Vec<Characteristic>>,
    setup: Vec<CubeCommand>,
    dropped: AtomicU64,
}

fn find(p: &Peripheral, ch: Characteristic) -> Result<btleplug::api::Characteristic, LinkError> {
    let uuid = Uuid::from_u128(ch.uuid());
    p.characteristics().into_iter().find(|c| c.uuid == uuid).ok_or(LinkError::MissingCharacteristic(ch))
}

async fn timed<T>(
    d: Duration,
    f: impl core::future::Future<Output = btleplug::Result<T>>,
) -> Result<T, LinkError> {
    tokio::time::timeout(d, f).await.map_err(|_| LinkError::Timeout(d))?.map_err(transport)
}

/// Connect (if needed), discover, check the service, subscribe, and write the setup.
async fn open(p: &Peripheral, shared: &Shared, options: &ConnectOptions) -> Result<(), LinkError> {
    if !p.is_connected().await.unwrap_or(false) {
        timed(options.connect_timeout, p.connect()).await?;
    }
    timed(options.connect_timeout, p.discover_services()).await?;
    if !p.services().iter().any(|s| s.uuid == SERVICE) {
        let _ = p.disconnect().await;
        return Err(LinkError::Transport(
            "the device does not expose the toio Core Cube service".to_string(),
        ));
    }
    let subs = shared.subscriptions.lock().map(|s| s.clone()).unwrap_or_default();
    for ch in subs {
        let c = find(p, ch)?;
        if !c.properties.intersects(CharPropFlags::NOTIFY | CharPropFlags::INDICATE) {
            return Err(LinkError::Unsupported { characteristic: ch, operation: "notifications" });
        }
        p.subscribe(&c).await.map_err(transport)?;
    }
    for cmd in &shared.setup {
        let frame = cmd.encode().map_err(|e| LinkError::Transport(format!("setup command: {e}")))?;
        let c = find(p, cmd.characteristic())?;
        p.write(&c, &frame, write_type(cmd.write_mode())).await.map_err(transport)?;
        // Setup goes out before the link is handed over, paced like any other write.
        tokio::time::sleep(options.write_interval).await;
    }
    Ok(())
}

fn write_type(m: WriteMode) -> WriteType {
    match m {
        WriteMode::WithResponse => WriteType::WithResponse,
        WriteMode::WithoutResponse => WriteType::WithoutResponse,
    }
}

type NoteStream =
    core::pin::Pin<alloc::boxed::Box<dyn futures::Stream<Item = btleplug::api::ValueNotification> + Send>>;
type EventStream = core::pin::Pin<alloc::boxed::Box<dyn futures::Stream<Item = CentralEvent> + Send>>;

/// Forward notifications, watch for the link dropping, reconnect.
async fn supervise(
    p: Peripheral,
    shared: Arc<Shared>,
    options: ConnectOptions,
    tx: mpsc::Sender<Result<RawNotification, LinkError>>,
    mut central: EventStream,
    mut notes: NoteStream,
) {
    let id = p.id();
    // BlueZ can miss a disconnection event (or the event stream can end): poll as a backup.
    let mut poll = tokio::time::interval(LINK_POLL_INTERVAL);
    poll.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    loop {
        // Connected: forward until the device disconnects.
        loop {
            tokio::select! {
                n = notes.next() => match n {
                    Some(n) => {
                        if let Some(ch) = Characteristic::from_uuid(n.uuid.as_u128()) {
                            match tx.try_send(Ok((ch, n.value))) {
                                Ok(()) => {}
                                Err(mpsc::error::TrySendError::Full(_)) => { shared.dropped.fetch_add(1, Ordering::Relaxed); }
                                Err(mpsc::error::TrySendError::Closed(_)) => return,
                            }
                        }
                    }
                    None => break,
                },
                e = central.next() => match e {
                    Some(CentralEvent::DeviceDisconnected(d)) if d == id => break,
                    Some(_) => {}
                    // The adapter's event stream ended: rely on polling from now on.
                    None => central = alloc::boxed::Box::pin(futures::stream::pending()),
                },
                _ = poll.tick() => {
                    if !p.is_connected().await.unwrap_or(true) {
                        break;
                    }
                }
            }
        }
        shared.connected.store(false, Ordering::SeqCst);
        if tx.send(Err(LinkError::Disconnected)).await.is_err() {
            return;
        }
        // Disconnected: retry with exponential backoff.
        let mut backoff = options.reconnect.initial_backoff;
        let mut attempt: u32 = 0;
        loop {
            attempt = attempt.saturating_add(1);
            if options.reconnect.max_attempts.is_some_and(|max| attempt > max) {
                let _ = tx.send(Err(LinkError::ReconnectFailed(attempt - 1))).await;
                return;
            }
            tokio::time::sleep(backoff).await;
            if tx.is_closed() {
                return;
            }
            if let Ok(s) = p.notifications().await
                && open(&p, &shared, &options).await.is_ok()
            {
                notes = s;
                shared.connected.store(true, Ordering::SeqCst);
                break;
            }
            backoff = (backoff * 2).min(options.reconnect.max_backoff);
        }
    }
}

/// A connected cube. Implements [`CubeLink`]; writes are paced, and the link reconnects in
/// the background after a drop. Dropping it stops the background task (call
/// [`BleCube::disconnect`] to also drop the connection at once).
#[derive(Debug)]
pub struct BleCube {
    info: CubeInfo,
    peripheral: Peripheral,
    shared: Arc<Shared>,
    rx: mpsc::Receiver<Result<RawNotification, LinkError>>,
    pacer: Pacer,
    task: tokio::task::JoinHandle<()>,
}

impl BleCube {
    /// What the scan found.
    pub fn info(&self) -> &CubeInfo {
        &self.info
    }

    /// The advertised name, or the address.
    pub fn name(&self) -> &str {
        self.info.name.as_deref().unwrap_or(&self.info.address)
    }

    /// Notifications dropped because the buffer was full.
    pub fn dropped_notifications(&self) -> u64 {
        self.shared.dropped.load(Ordering::Relaxed)
    }

    /// Read a characteristic's current value (e.g. battery, or the configuration after a
    /// version request).
    ///
    /// # Errors
    /// [`LinkError`] if disconnected or the read fails.
    pub async fn read(&mut self, characteristic: Characteristic) -> Result<Vec<u8>, LinkError> {
        if !self.is_connected() {
            return Err(LinkError::Disconnected);
        }
        let c = find(&self.peripheral, characteristic)?;
        self.peripheral.read(&c).await.map_err(transport)
    }

    /// Stop the background task and disconnect.
    ///
    /// # Errors
    /// [`LinkError::Transport`] if the disconnection fails.
    pub async fn disconnect(self) -> Result<(), LinkError> {
        self.task.abort();
        self.shared.connected.store(false, Ordering::SeqCst);
        self.peripheral.disconnect().await.map_err(transport)
    }
}

impl Drop for BleCube {
    fn drop(&mut self) {
        self.task.abort();
    }
}

impl CubeLink for BleCube {
    async fn write(
        &mut self,
        characteristic: Characteristic,
        bytes: &[u8],
        mode: WriteMode,
    ) -> Result<(), LinkError> {
        if !self.is_connected() {
            return Err(LinkError::Disconnected);
        }
        let c = find(&self.peripheral, characteristic)?;
        let (flag, operation) = match mode {
            WriteMode::WithResponse => (CharPropFlags::WRITE, "write with response"),
            WriteMode::WithoutResponse => (CharPropFlags::WRITE_WITHOUT_RESPONSE, "write without response"),
        };
        if !c.properties.contains(flag) {
            return Err(LinkError::Unsupported { characteristic, operation });
        }
        self.pacer.wait().await;
        self.peripheral.write(&c, bytes, write_type(mode)).await.map_err(transport)
    }

    async fn subscribe(&mut self, characteristic: Characteristic) -> Result<(), LinkError> {
        if !characteristic.notifies() {
            return Err(LinkError::Unsupported { characteristic, operation: "notifications" });
        }
        if !self.is_connected() {
            return Err(LinkError::Disconnected);
        }
        let c = find(&self.peripheral, characteristic)?;
        self.peripheral.subscribe(&c).await.map_err(transport)?;
        if let Ok(mut subs) = self.shared.subscriptions.lock()
            && !subs.contains(&characteristic)
        {
            subs.push(characteristic);
        }
        Ok(())
    }

    async fn next_notification(&mut self) -> Result<RawNotification, LinkError> {
        self.rx.recv().await.unwrap_or(Err(LinkError::Closed))
    }

    fn try_next_notification(&mut self) -> Result<Option<RawNotification>, LinkError> {
        match self.rx.try_recv() {
            Ok(r) => r.map(Some),
            Err(mpsc::error::TryRecvError::Empty) => Ok(None),
            Err(mpsc::error::TryRecvError::Disconnected) => Err(LinkError::Closed),
        }
    }

    fn is_connected(&self) -> bool {
        self.shared.connected.load(Ordering::SeqCst)
    }
}

/// Blocking wrappers for programs without an async runtime (the CLI).
pub mod blocking {
    use super::*;

    fn runtime() -> Result<tokio::runtime::Runtime, ToioError> {
        tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .map_err(|e| ToioError::Bluetooth(format!("cannot start the async runtime: {e}")))
    }

    /// Open the adapter and scan (see [`BleCentral::scan`]).
    ///
    /// # Errors
    /// [`ToioError::NoAdapter`] when there is no usable adapter, else as
    /// [`BleCentral::scan`].
    pub fn scan(options: &ScanOptions) -> Result<Vec<CubeInfo>, ToioError> {
        runtime()?.block_on(async {
            let central = BleCentral::new().await?;
            central.scan(options).await
        })
    }
}
