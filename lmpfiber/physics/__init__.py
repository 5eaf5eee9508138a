"""The physics of a network, written once: conventions, the :class:`Network`, bond and
bending energy terms, simple-shear kinematics."""

from .network import NO_FIBER, Box, Network

__all__ = ["Box", "Network", "NO_FIBER"]
