"""Mission files in: YAML read safely (`yamlsafe`), checked field by field (`field_checks`,
`schema_errors`, `problems`: one line per problem naming the file, line, field and fix), and
frozen typed models out (`model`: `Mission` and its parts; `patrol`, `gcs`, `shapes`: the
sections of their own). Nothing here knows a map, a vehicle or a clock."""

from .model import (
    PX4_SITL_HOME,
    LineMap,
    LocatedMission,
    Mission,
    MissionError,
    MissionProblem,
    Problem,
    load_mission,
    mission_error,
    parse_located,
    parse_mission,
    radios,
    read_mission_text,
    read_signing_key,
    signing_key_problem,
)

__all__ = ["PX4_SITL_HOME", "LineMap", "LocatedMission", "Mission", "MissionError", "MissionProblem", "Problem",
           "load_mission", "mission_error", "parse_located", "parse_mission", "read_mission_text", "radios",
           "read_signing_key", "signing_key_problem"]
