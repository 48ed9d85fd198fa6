"""The interactive front ends: the desktop viewer with its panel, and the notebook widget.
Each holds a ``Renderer`` and releases it."""
