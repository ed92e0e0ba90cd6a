"""Robot links in simulated time: baud-limited, latent, lossy byte channels."""
from .model import Channel, ChannelStats, Link, LinkConfig

__all__ = ["Channel", "ChannelStats", "Link", "LinkConfig"]
