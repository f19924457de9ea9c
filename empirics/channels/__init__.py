"""Communication channels: one module per family, one interface (``base.Channel``).

``load(name)`` returns a configured channel; ``names()`` lists the conditions and
``rate_table()`` their configured rates in bits per decision.
"""

from empirics.channels.base import Channel, ChannelContext, ChannelOutput, perplexity
from empirics.channels.registry import CONDITIONS, load, names, rate_table

__all__ = [
    "CONDITIONS",
    "Channel",
    "ChannelContext",
    "ChannelOutput",
    "load",
    "names",
    "perplexity",
    "rate_table",
]
