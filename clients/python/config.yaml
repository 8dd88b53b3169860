# openapi-python-client settings for the rover-planner client
# (clients/python/run.sh generates it from openapi/openapi.json).
project_name_override: rover-planner-client
package_name_override: rover_planner_client
# Bodies the generator has no reader for, read as what they are on the wire:
# files as bytes (File), text as str, GeoJSON as JSON.
content_type_overrides:
  image/png: application/octet-stream
  image/tiff: application/octet-stream
  image/svg+xml: text/plain
  text/csv: text/plain
  application/gpx+xml: text/plain
  application/vnd.google-earth.kml+xml: text/plain
  application/x-esri-ascii-grid: text/plain
  application/openmetrics-text: text/plain
  application/geo+json: application/json
  application/problem+json: application/json
  text/event-stream: text/plain
