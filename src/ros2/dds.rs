//! The DDS side: a ROS 2 node (ros2-client over RustDDS) and typed publishers and
//! subscriptions for the [`super::msg`] types, with ROS 2's naming (topic `/joy` is DDS
//! topic `rt/joy`, type `sensor_msgs::msg::dds_::Joy_`).
//!
//! QoS: publishers are reliable and subscriptions best-effort, both keep-last 1 (the
//! bridge's `/odom` subscription: the last 100, so that no pose is lost between reads) and
//! volatile (ros2-client's defaults), so each matches either kind of peer (a reliable writer
//! serves a best-effort reader; a best-effort reader takes from either); `/tf_static` is
//! transient-local, as tf2 expects. The domain is `ROS_DOMAIN_ID` (0 when unset).

use ros2_client::{
    Context, MessageTypeName, Name, Node, NodeName, NodeOptions, Publisher, QosProfile,
    Subscription,
    qos::{Durability, History, WhenFull},
};

use super::msg::RosType;

/// A DDS or naming failure.
#[derive(Debug, thiserror::Error)]
pub enum DdsError {
    /// A topic or node name ROS 2 does not accept.
    #[error("bad ROS 2 name `{name}`: {reason}")]
    Name { name: String, reason: String },
    /// `ROS_DOMAIN_ID` is not a domain number.
    #[error("ROS_DOMAIN_ID `{0}` is not a number in 0..=232")]
    Domain(String),
    /// The middleware refused to create an entity.
    #[error("DDS: {0}")]
    Create(String),
    /// Publishing failed.
    #[error("DDS write on `{topic}`: {reason}")]
    Write { topic: String, reason: String },
}

impl DdsError {
    /// Whether the user's input (a name, the domain) is at fault.
    pub fn is_input(&self) -> bool {
        matches!(self, DdsError::Name { .. } | DdsError::Domain(_))
    }
}

/// A ROS 2 node.
pub struct RosNode {
    node: Node,
}

/// The domain from `ROS_DOMAIN_ID`.
pub fn domain_id() -> Result<u16, DdsError> {
    match std::env::var("ROS_DOMAIN_ID") {
        Err(_) => Ok(0),
        Ok(s) if s.trim().is_empty() => Ok(0),
        Ok(s) => s
            .trim()
            .parse::<u16>()
            .ok()
            .filter(|d| *d <= 232)
            .ok_or(DdsError::Domain(s)),
    }
}

/// Checks a topic name as ROS 2 would take it (`/cmd_vel`, `chair/joy`).
pub fn topic_name(name: &str) -> Result<Name, DdsError> {
    Name::parse(name).map_err(|e| DdsError::Name {
        name: name.into(),
        reason: format!("{e:?}"),
    })
}

impl RosNode {
    /// A node `name` (no rosout) in the domain of `ROS_DOMAIN_ID`.
    pub fn new(name: &str) -> Result<Self, DdsError> {
        let domain = domain_id()?;
        let ctx = Context::with_options(ros2_client::dds::ContextOptions::new().domain_id(domain))
            .map_err(|e| DdsError::Create(format!("{e:?}")))?;
        let node_name = NodeName::new("/", name).map_err(|e| DdsError::Name {
            name: name.into(),
            reason: format!("{e:?}"),
        })?;
        let node = ctx
            .new_node(node_name, NodeOptions::new().enable_rosout(false))
            .map_err(|e| DdsError::Create(format!("{e:?}")))?;
        Ok(Self { node })
    }

    fn topic<M: RosType>(
        &self,
        name: &str,
        qos: &QosProfile,
    ) -> Result<ros2_client::dds::rustdds::Topic, DdsError> {
        self.node
            .create_topic(
                &topic_name(name)?,
                MessageTypeName::new(M::PACKAGE, M::NAME),
                qos,
            )
            .map_err(|e| DdsError::Create(format!("topic {name}: {e:?}")))
    }

    /// A publisher on `name`.
    pub fn publisher<M: RosType + ros2_client::Message>(
        &mut self,
        name: &str,
    ) -> Result<RosPublisher<M>, DdsError> {
        self.publisher_qos(name, QosProfile::publisher_default())
    }

    /// A transient-local publisher keeping the last `depth` messages (`/tf_static`).
    pub fn latched_publisher<M: RosType + ros2_client::Message>(
        &mut self,
        name: &str,
        depth: usize,
    ) -> Result<RosPublisher<M>, DdsError> {
        self.publisher_qos(
            name,
            QosProfile::publisher_default()
                .reliability_reliable(WhenFull::DEFAULT)
                .durability(Durability::TransientLocal)
                .history(History::KeepLast { depth }),
        )
    }

    fn publisher_qos<M: RosType + ros2_client::Message>(
        &mut self,
        name: &str,
        qos: QosProfile,
    ) -> Result<RosPublisher<M>, DdsError> {
        let topic = self.topic::<M>(name, &qos)?;
        let inner = self
            .node
            .create_publisher::<M>(&topic, Some(qos))
            .map_err(|e| DdsError::Create(format!("publisher {name}: {e:?}")))?;
        Ok(RosPublisher {
            inner,
            topic: name.into(),
        })
    }

    /// A subscription on `name`.
    pub fn subscription<M: RosType + ros2_client::Message>(
        &mut self,
        name: &str,
    ) -> Result<RosSubscription<M>, DdsError> {
        self.subscription_qos(name, QosProfile::subscription_default())
    }

    /// A subscription on `name` keeping the last `depth` messages between reads (`/odom`,
    /// whose every pose the bridge keeps).
    pub fn subscription_keeping<M: RosType + ros2_client::Message>(
        &mut self,
        name: &str,
        depth: usize,
    ) -> Result<RosSubscription<M>, DdsError> {
        self.subscription_qos(
            name,
            QosProfile::subscription_default().history(History::KeepLast { depth }),
        )
    }

    fn subscription_qos<M: RosType + ros2_client::Message>(
        &mut self,
        name: &str,
        qos: QosProfile,
    ) -> Result<RosSubscription<M>, DdsError> {
        let topic = self.topic::<M>(name, &qos)?;
        let inner = self
            .node
            .create_subscription::<M>(&topic, Some(qos))
            .map_err(|e| DdsError::Create(format!("subscription {name}: {e:?}")))?;
        Ok(RosSubscription {
            inner,
            topic: name.into(),
        })
    }
}

/// A typed publisher.
pub struct RosPublisher<M: RosType + ros2_client::Message> {
    inner: Publisher<M>,
    topic: String,
}

impl<M: RosType + ros2_client::Message> RosPublisher<M> {
    pub fn publish(&self, m: M) -> Result<(), DdsError> {
        self.inner.publish(m).map_err(|e| DdsError::Write {
            topic: self.topic.clone(),
            reason: e.to_string(),
        })
    }
}

/// A typed subscription.
pub struct RosSubscription<M: RosType + ros2_client::Message> {
    inner: Subscription<M>,
    topic: String,
}

impl<M: RosType + ros2_client::Message> RosSubscription<M> {
    /// Everything received since the last call, oldest first; a sample that does not
    /// deserialize is reported on stderr once per call and dropped.
    pub fn drain(&self) -> Vec<M> {
        let mut out = Vec::new();
        loop {
            match self.inner.take() {
                Ok(Some((m, _))) => out.push(m),
                Ok(None) => break,
                Err(e) => {
                    eprintln!("warning: {}: dropped a sample: {e:?}", self.topic);
                    break;
                }
            }
        }
        out
    }

    /// The newest message received since the last call.
    pub fn latest(&self) -> Option<M> {
        self.drain().pop()
    }
}
