"""Generated protobuf modules for the mission log (tools/gen_protos.py). Do not edit."""
