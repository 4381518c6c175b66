//! iceoryx2 shared memory: full-resolution particle frames ([`crate::msgs::frame`]) on a
//! publish-subscribe service of `[u8]` slices (type name `u8`), written straight into loaned
//! shared memory. The service is [`NodeConfig::shm_service`]: `<namespace>/particles` unless
//! `shm.service` names one. Subscribers in C++ (`iox::Slice<uint8_t>`) or Python
//! (`iox2.Slice[ctypes.c_uint8]`) open the service, which the node creates; its settings:
//! 1 publisher, up to 8 subscribers, history 1, subscriber buffer `shm.subscriber_buffer`,
//! oldest frame dropped when a subscriber's buffer is full.

use super::{Transport, TransportError};
use crate::contract::{NodeConfig, TopicInfo};
use crate::export::ExportFrame;
use crate::msgs::frame::{FrameHeader, write_frame};
use iceoryx2::port::publisher::PublisherCreateError;
use iceoryx2::prelude::*;

const NAME: &str = "shm";

fn err(e: impl std::fmt::Debug) -> TransportError {
    TransportError::new(NAME, format!("{e:?}"))
}

/// The iceoryx2 node, service and publisher.
pub struct ShmTransport {
    _node: Node<ipc::Service>,
    _service:
        iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, [u8], ()>,
    publisher: iceoryx2::port::publisher::Publisher<ipc::Service, [u8], ()>,
}

impl ShmTransport {
    /// Creates (or opens) the service and a publisher whose slices grow with the frames.
    pub fn open(config: &NodeConfig) -> Result<ShmTransport, TransportError> {
        // iceoryx2 logs to stderr; only its errors concern a user (IOX2_LOG_LEVEL overrides).
        set_log_level_from_env_or(LogLevel::Error);
        let node_name: NodeName = config.node.name.as_str().try_into().map_err(err)?;
        let node = NodeBuilder::new()
            .name(&node_name)
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .map_err(err)?;
        let service = config.shm_service();
        let service_name: ServiceName = service.as_str().try_into().map_err(err)?;
        let buffer = config.shm.subscriber_buffer.max(1);
        let port_factory = node
            .service_builder(&service_name)
            .publish_subscribe::<[u8]>()
            .max_publishers(1)
            .max_subscribers(8)
            .history_size(1)
            .subscriber_max_buffer_size(buffer)
            .enable_safe_overflow(true)
            .open_or_create()
            .map_err(err)?;
        let publisher = port_factory
            .publisher_builder()
            .initial_max_slice_len(1 << 20)
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .create()
            .map_err(|e| match e {
                PublisherCreateError::ExceedsMaxSupportedPublishers => TransportError::new(
                    NAME,
                    format!(
                        "iceoryx2 service `{service}` already has its publisher (another node \
                         on this host?): give this node another `node.namespace`, or set \
                         `shm.service`"
                    ),
                ),
                e => err(e),
            })?;
        Ok(ShmTransport {
            _node: node,
            _service: port_factory,
            publisher,
        })
    }

    /// Writes `frame` straight into loaned shared memory and sends it; returns how many
    /// subscribers it reached.
    pub fn send_frame(&mut self, frame: &ExportFrame) -> Result<usize, TransportError> {
        let size = FrameHeader::frame_size(frame.columns.len(), frame.particle_count());
        let mut sample = self.publisher.loan_slice_uninit(size).map_err(err)?;
        let payload = sample.payload_mut();
        // SAFETY: `payload` is `payload.len()` writable bytes; zeroing them all (one memset,
        // where a byte loop is left to the optimiser) initialises the sample.
        unsafe { std::ptr::write_bytes(payload.as_mut_ptr(), 0, payload.len()) };
        // SAFETY: every byte was just initialised.
        let mut sample = unsafe { sample.assume_init() };
        write_frame(frame, sample.payload_mut());
        sample.send().map_err(err)
    }
}

impl Transport for ShmTransport {
    fn name(&self) -> &'static str {
        NAME
    }

    /// Messages go over the other transports; this one carries frames only.
    fn publish(&mut self, _: &TopicInfo, _: f64, _: &[u8]) -> Result<(), TransportError> {
        Ok(())
    }

    fn publish_frame(&mut self, frame: &ExportFrame) -> Result<bool, TransportError> {
        self.send_frame(frame).map(|_| true)
    }

    fn takes_frames(&self) -> bool {
        true
    }
}
