"""The particle fields an output frame may hold (``output.fields``), and those a restart reads."""

#: particle fields an output frame may hold
OUTPUT_FIELDS = ("position", "velocity", "pressure", "kind", "id", "volume", "free_surface",
                 "analysis_position")
#: fields every frame holds, whatever ``output.fields`` asks for: what a restart reads
RESTART_FIELDS = ("position", "velocity", "pressure", "kind", "id", "volume")
