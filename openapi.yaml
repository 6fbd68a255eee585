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
  /v1/cycles/evaluate:
    post:
      tags:
      - native
      summary: Energy of a drive trace, as `ecoroute cycle` computes it.
      operationId: evaluate_cycle
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/CycleRequest'
        required: true
      responses:
        '200':
          description: Energy and its breakdown
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/CycleResult'
        '400':
          description: Malformed trace or parameter, or too many samples
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '404':
          description: Unknown vehicle
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '413':
          description: Body over the size limit
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '415':
          description: Body is not JSON
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '503':
          description: Over the concurrency limit (see Retry-After)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
  /v1/drivers:
    get:
      tags:
      - native
      summary: The driver presets.
      operationId: list_drivers
      responses:
        '200':
          description: Every driver preset
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ProfileList'
  /v1/drivers/{id}:
    get:
      tags:
      - native
      summary: One driver preset.
      operationId: get_driver
      parameters:
      - name: id
        in: path
        description: Preset name (e.g. `typical`) or stored profile id
        required: true
        schema:
          type: string
      responses:
        '200':
          description: The preset or stored profile
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ProfileDocument'
        '404':
          description: No such driver
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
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
  /v1/vehicles:
    get:
      tags:
      - native
      summary: The vehicle presets.
      operationId: list_vehicles
      responses:
        '200':
          description: Every vehicle preset
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ProfileList'
  /v1/vehicles/{id}:
    get:
      tags:
      - native
      summary: One vehicle preset.
      operationId: get_vehicle
      parameters:
      - name: id
        in: path
        description: Preset name (e.g. `volt-2013`) or stored profile id
        required: true
        schema:
          type: string
      responses:
        '200':
          description: The preset or stored profile
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ProfileDocument'
        '404':
          description: No such vehicle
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
    CycleFuel:
      type: object
      required:
      - litres
      - co2_g
      - l_per_100km
      - energy_wh
      properties:
        co2_g:
          type: number
          format: double
        energy_wh:
          type: number
          format: double
        l_per_100km:
          type: number
          format: double
        litres:
          type: number
          format: double
    CycleInfeasible:
      type: object
      required:
      - count
      - first_indices
      properties:
        count:
          type: integer
          format: int64
          description: Steps beyond the vehicle's torque, power or battery limits.
          minimum: 0
        first_indices:
          type: array
          items:
            type: integer
            format: int64
            minimum: 0
    CycleRequest:
      type: object
      description: |-
        A drive as samples: `time_s[i]`, `speed_mps[i]`, and optionally `grade[i]` (rise over
        run) and `lat_accel_mps2[i]`, each as long as `time_s`.
      required:
      - time_s
      - speed_mps
      properties:
        grade:
          type: array
          items:
            type: number
            format: double
        initial_soc:
          type:
          - number
          - 'null'
          format: double
          description: 'State of charge at the start, 0 to 1 (default: the vehicle''s).'
        lat_accel_mps2:
          type: array
          items:
            type: number
            format: double
        speed_mps:
          type: array
          items:
            type: number
            format: double
        time_s:
          type: array
          items:
            type: number
            format: double
        vehicle:
          oneOf:
          - $ref: '#/components/schemas/ProfileRef'
            description: Preset name (default `volt-2013`), stored profile id, or inline parameters.
          - type: 'null'
      additionalProperties: false
      example:
        speed_mps:
        - 0
        - 2
        - 4
        - 6
        - 4
        - 0
        time_s:
        - 0
        - 1
        - 2
        - 3
        - 4
        - 5
        vehicle: volt-2013
    CycleResult:
      type: object
      description: The powertrain's result for the trace.
      required:
      - vehicle
      - samples
      - distance_m
      - duration_s
      - dc_wh
      - ac_wh
      - dc_wh_per_km
      - ac_wh_per_km
      - dc_wh_per_mi
      - ac_wh_per_mi
      - source_wh
      - wheel_wh
      - braking_wh
      - regen_to_battery_wh
      - infeasible
      - breakdown
      properties:
        ac_wh:
          type: number
          format: double
          description: Wall energy (0 for a combustion car).
        ac_wh_per_km:
          type: number
          format: double
        ac_wh_per_mi:
          type: number
          format: double
        braking_wh:
          type: number
          format: double
        breakdown:
          type: object
          description: Energy by cause, Wh.
          additionalProperties:
            type: number
            format: double
          propertyNames:
            type: string
        dc_wh:
          type: number
          format: double
          description: Battery-terminal energy (0 for a combustion car).
        dc_wh_per_km:
          type: number
          format: double
        dc_wh_per_mi:
          type: number
          format: double
        distance_m:
          type: number
          format: double
        duration_s:
          type: number
          format: double
        final_soc:
          type:
          - number
          - 'null'
          format: double
        fuel:
          oneOf:
          - $ref: '#/components/schemas/CycleFuel'
          - type: 'null'
        infeasible:
          $ref: '#/components/schemas/CycleInfeasible'
        peak_current_a:
          type:
          - number
          - 'null'
          format: double
        regen_to_battery_wh:
          type: number
          format: double
        samples:
          type: integer
          format: int64
          minimum: 0
        source_wh:
          type: number
          format: double
          description: Energy drawn from the store (cells or fuel); the breakdown sums to it.
        vehicle:
          type: string
        wheel_wh:
          type: number
          format: double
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
    ProfileDocument:
      type: object
      description: |-
        One preset or stored profile. What `GET` returns here, a `POST` of the store accepts
        back as a new profile (it reads `name` and `document`).
      required:
      - id
      - name
      - preset
      - document
      properties:
        document:
          type: object
          description: |-
            The parameters: a `Vehicle` (mass, road load, powertrain ...) or a `Driver`
            (A_latmax, ΔC_max, acceleration peaks, easement time ...).
        id:
          type: string
        name:
          type: string
        preset:
          type: boolean
          description: True for the built-in presets (they cannot be changed).
    ProfileList:
      type: object
      required:
      - profiles
      properties:
        profiles:
          type: array
          items:
            $ref: '#/components/schemas/ProfileDocument'
    ProfileRef:
      oneOf:
      - type: string
        description: Preset name or stored profile id
      - type: object
        description: Inline parameters, as `document` of GET /v1/vehicles/{id} or /v1/drivers/{id}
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
