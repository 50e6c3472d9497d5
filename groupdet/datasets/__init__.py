"""Dataset adapters: each turns one dataset format into :class:`groupdet.tracks.TrackWindow` s."""
