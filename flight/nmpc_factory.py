"""The NMPC its options ask for: :func:`make_nmpc` (the one place that knows both controllers)."""

from __future__ import annotations

from aircraft.point_mass import InnerLoopLags
from aircraft.types import Envelope
from flight.nmpc import NMPCController
from flight.nmpc_options import NMPCOptions, nmpc_options
from flight.nmpc_rti import RTIController


def make_nmpc(envelope: Envelope, lags: InnerLoopLags, options: dict | NMPCOptions | None = None, **kwargs):
    """The NMPC its options ask for: ``solver = "rti"`` (:class:`flight.nmpc_rti.RTIController`) or ``"sqpmethod"``."""
    options = options if isinstance(options, NMPCOptions) else nmpc_options(options)
    if options.solver == "rti":
        return RTIController(envelope, lags, options, **kwargs)
    return NMPCController(envelope, lags, options, **kwargs)
