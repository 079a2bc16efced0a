"""Input and output: JSON, every CSV the product reads or writes, the replay file contract
(frames.npz), progress reporting, and the base class of bad-input errors."""
