openapi: 3.1.0
info:
  title: ecoroute
  description: 'Eco-routing: which way costs the least energy. Native API under /v1 (coordinates are [lon, lat], GeoJSON order) and OSRM-compatible /route, /table and /nearest.'
  license:
    name: MIT OR Apache-2.0
  version: 0.1.0
paths:
  /health:
    get:
      tags:
      - ops
      summary: 'Alive: the process answers.'
      operationId: health
      responses:
        '200':
          description: The process is alive
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Health'
  /metrics:
    get:
      tags:
      - ops
      summary: |-
        Prometheus text exposition: request counts and latency histograms by route and
        status, requests in flight, graph size.
      operationId: metrics_text
      responses:
        '200':
          description: Prometheus text format
          content:
            text/plain:
              schema:
                type: string
  /ready:
    get:
      tags:
      - ops
      summary: 'Ready: the graph is loaded and every backend (the database, once there is one) answers.'
      operationId: ready
      responses:
        '200':
          description: Ready to route
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Readiness'
        '503':
          description: Not ready; the body says why
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Readiness'
  /v1/map/features:
    get:
      tags:
      - native
      summary: Curves or stop controls inside a box, as GeoJSON points.
      operationId: map_features
      parameters:
      - name: bbox
        in: query
        description: '`min_lon,min_lat,max_lon,max_lat` in degrees.'
        required: true
        schema:
          type: string
        example: 14.45,35.85,14.52,35.92
      - name: kind
        in: query
        description: '`curves` (curves along roads) or `stops` (stop controls facing a direction of travel).'
        required: true
        schema:
          $ref: '#/components/schemas/FeatureKind'
      responses:
        '200':
          description: GeoJSON FeatureCollection of points
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/FeatureCollection'
        '400':
          description: Malformed or out-of-range bbox or kind
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '503':
          description: Over the concurrency limit
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
components:
  schemas:
    CheckResult:
      type: object
      required:
      - name
      - ok
      properties:
        error:
          type:
          - string
          - 'null'
        name:
          type: string
        ok:
          type: boolean
    ErrorBody:
      type: object
      description: The body of every error answer.
      required:
      - code
      - message
      properties:
        code:
          type: string
          description: A stable machine-readable code, e.g. `InvalidCoordinate`, `NoRoute`, `TooBig`.
        message:
          type: string
          description: What went wrong, naming the field or parameter.
    Feature:
      type: object
      required:
      - type
      - geometry
      - properties
      properties:
        geometry:
          $ref: '#/components/schemas/PointGeometry'
        properties:
          $ref: '#/components/schemas/FeatureProperties'
        type:
          type: string
          description: Always `Feature`.
    FeatureCollection:
      type: object
      required:
      - type
      - features
      - truncated
      properties:
        features:
          type: array
          items:
            $ref: '#/components/schemas/Feature'
        truncated:
          type: boolean
          description: True when the box held more than the server's feature limit and the list was cut.
        type:
          type: string
          description: Always `FeatureCollection`.
    FeatureProperties:
      type: object
      required:
      - kind
      - edge
      - way_id
      properties:
        angle_deg:
          type:
          - number
          - 'null'
          format: double
          description: 'Curves: total heading change, positive.'
        arc_length_m:
          type:
          - number
          - 'null'
          format: double
          description: 'Curves: length of the curved part.'
        control:
          type:
          - string
          - 'null'
          description: 'Stops: `stop`, `give_way`, `traffic_signals`, ...'
        edge:
          type: integer
          format: int32
          description: 'The directed edge (curves: one of the two directions of a two-way road).'
          minimum: 0
        kind:
          type: string
          description: '`curve` or `stop`.'
        node_osm_id:
          type:
          - integer
          - 'null'
          format: int64
          description: 'Stops: OSM id of the node the control stands at.'
        radius_m:
          type:
          - number
          - 'null'
          format: double
          description: 'Curves: radius of the arc.'
        side:
          type:
          - string
          - 'null'
          description: 'Curves: `left` or `right`, seen along the edge.'
        way_id:
          type: integer
          format: int64
    GraphInfo:
      type: object
      required:
      - source
      - nodes
      - edges
      properties:
        edges:
          type: integer
          format: int64
          minimum: 0
        nodes:
          type: integer
          format: int64
          minimum: 0
        source:
          type: string
    Health:
      type: object
      required:
      - status
      - version
      properties:
        status:
          type: string
          description: Always `ok` while the process answers.
        version:
          type: string
    PointGeometry:
      type: object
      required:
      - type
      - coordinates
      properties:
        coordinates:
          type: array
          items:
            type: number
            format: double
          description: '`[lon, lat]`.'
        type:
          type: string
          description: Always `Point`.
    Readiness:
      type: object
      required:
      - status
      - graph
      - checks
      properties:
        checks:
          type: array
          items:
            $ref: '#/components/schemas/CheckResult'
        graph:
          $ref: '#/components/schemas/GraphInfo'
        status:
          type: string
          description: '`ready`, or `not_ready` (with status 503) when the graph is empty or a backend fails.'
tags:
- name: native
  description: ecoroute's own JSON API
- name: osrm
  description: OSRM-compatible endpoints
- name: ops
  description: Health, readiness and metrics
