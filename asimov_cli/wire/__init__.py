"""The wire format: asimov-cli's generated protobuf classes and the pure codec over them.

`edge_cloud_pb2` is generated from proto/asimov_cli/wire/edge_cloud.proto by
scripts/gen-proto; never edit it by hand.
"""
