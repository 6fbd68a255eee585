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
  /nearest/v1/{profile}/{coordinates}:
    get:
      tags:
      - osrm
      summary: The `number` nearest road segments to one coordinate.
      operationId: osrm_nearest
      parameters:
      - name: profile
        in: path
        description: 'Ignored, as by osrm-routed: `driving`'
        required: true
        schema:
          type: string
        example: driving
      - name: coordinates
        in: path
        description: One `lon,lat`
        required: true
        schema:
          type: string
        example: 14.5035,35.8989
      - name: number
        in: query
        description: How many segments (default 1, at most 100)
        required: false
        schema:
          type: integer
          format: int32
          minimum: 0
      - name: radiuses
        in: query
        description: How far to look, metres, or `unlimited` (the default nearest-road radius)
        required: false
        schema:
          type: string
      - name: bearings
        in: query
        description: '`value,range`: only road directions heading within range of value (degrees); the entries are then directed'
        required: false
        schema:
          type: string
      - name: approaches
        in: query
        description: '`curb`: only the direction with the point on the kerb side of a two-way road'
        required: false
        schema:
          type: string
      - name: exclude
        in: query
        description: 'Classes to leave out: `toll`, `motorway`, `ferry`'
        required: false
        schema:
          type: string
      - name: snapping
        in: query
        description: '`any` also snaps to ferries; `default` does not'
        required: false
        schema:
          type: string
      responses:
        '200':
          description: '`code: Ok` and the waypoints, nearest first'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/OsrmNearestResponse'
        '400':
          description: 'OSRM error codes: InvalidUrl, InvalidQuery, InvalidOptions, InvalidValue, NoSegment, TooBig'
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
  /route/v1/{profile}/{coordinates}:
    get:
      tags:
      - osrm
      summary: |-
        Routes between the coordinates (origin, vias, destination), OSRM's shape, each with its
        energy. Coordinates are `lon,lat;lon,lat...`, `polyline(...)` or `polyline6(...)`.
      operationId: osrm_route
      parameters:
      - name: profile
        in: path
        description: 'Ignored, as by osrm-routed: `driving`'
        required: true
        schema:
          type: string
        example: driving
      - name: coordinates
        in: path
        description: '`lon,lat;lon,lat...`'
        required: true
        schema:
          type: string
        example: 14.5035,35.8989;14.4860,35.9110
      - name: alternatives
        in: query
        description: '`true`, `false` or a number of alternatives besides the best'
        required: false
        schema:
          type: string
      - name: overview
        in: query
        description: '`simplified` (default), `full` or `false`'
        required: false
        schema:
          type: string
      - name: geometries
        in: query
        description: '`polyline` (default), `polyline6` or `geojson`'
        required: false
        schema:
          type: string
      - name: steps
        in: query
        description: '`true` for turn-by-turn steps in every leg (default `false`)'
        required: false
        schema:
          type: boolean
      - name: language
        in: query
        description: Step names from `name:<language>` where tagged, e.g. `en`
        required: false
        schema:
          type: string
      - name: annotations
        in: query
        description: '`true`, `false`, or a list of `distance`, `duration`, `speed`, `weight` (weight with objective time or distance), `nodes`'
        required: false
        schema:
          type: string
      - name: radiuses
        in: query
        description: Snapping radius per coordinate (`unlimited` or metres); the largest applies to all
        required: false
        schema:
          type: string
      - name: exclude
        in: query
        description: 'Road classes to keep off: any of `toll`, `motorway`, `ferry`, comma-separated'
        required: false
        schema:
          type: string
      - name: bearings
        in: query
        description: 'Per coordinate `value,range` in degrees (or empty): snap only to a road whose direction of travel is within range'
        required: false
        schema:
          type: string
      - name: approaches
        in: query
        description: 'Per coordinate `curb` or `unrestricted` (or empty): curb arrives and departs with the point on the kerb side of traffic'
        required: false
        schema:
          type: string
      - name: continue_straight
        in: query
        description: '`true` forbids turning around at vias; `false` or `default` (default) allows it'
        required: false
        schema:
          type: string
      - name: snapping
        in: query
        description: '`default` snaps to roads only, `any` to ferries as well'
        required: false
        schema:
          type: string
      - name: vehicle
        in: query
        description: Vehicle preset or stored id (default `volt-2013`)
        required: false
        schema:
          type: string
      - name: driver
        in: query
        description: Driver preset or stored id (default `typical`)
        required: false
        schema:
          type: string
      - name: objective
        in: query
        description: '`energy` (default), `time`, `distance` or `cost`'
        required: false
        schema:
          type: string
      - name: signals
        in: query
        description: '`expected` (default), `worst` or `best`'
        required: false
        schema:
          type: string
      responses:
        '200':
          description: '`code: Ok` and the routes, best first'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/OsrmRouteResponse'
        '400':
          description: 'OSRM error codes: InvalidUrl, InvalidQuery, InvalidValue, InvalidOptions, NoSegment, NoRoute, TooBig'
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
        '504':
          description: Past the request deadline
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
  /table/v1/{profile}/{coordinates}:
    get:
      tags:
      - osrm
      summary: Durations (and distances, energies) between the coordinates, OSRM's shape.
      operationId: osrm_table
      parameters:
      - name: profile
        in: path
        description: 'Ignored, as by osrm-routed: `driving`'
        required: true
        schema:
          type: string
        example: driving
      - name: coordinates
        in: path
        description: '`lon,lat;lon,lat...`'
        required: true
        schema:
          type: string
        example: 14.5035,35.8989;14.4860,35.9110;14.4950,35.9050
      - name: sources
        in: query
        description: Indices `0;2` or `all`
        required: false
        schema:
          type: string
      - name: destinations
        in: query
        description: Indices `1;3` or `all`
        required: false
        schema:
          type: string
      - name: annotations
        in: query
        description: List of `duration` (default), `distance`, `energy`
        required: false
        schema:
          type: string
      - name: radiuses
        in: query
        description: Snapping radius per coordinate; the largest applies to all
        required: false
        schema:
          type: string
      - name: bearings
        in: query
        description: 'Per coordinate `value,range` or empty: snap only to a road direction heading within range of value'
        required: false
        schema:
          type: string
      - name: approaches
        in: query
        description: Per coordinate `curb` or `unrestricted` (empty)
        required: false
        schema:
          type: string
      - name: snapping
        in: query
        description: '`any` also snaps to ferries; `default` does not'
        required: false
        schema:
          type: string
      - name: exclude
        in: query
        description: 'Road classes to keep off: any of `toll`, `motorway`, `ferry`, comma-separated; no point snaps to them and no path uses them'
        required: false
        schema:
          type: string
      - name: vehicle
        in: query
        description: Vehicle preset or stored id (default `volt-2013`)
        required: false
        schema:
          type: string
      - name: driver
        in: query
        description: Driver preset or stored id (default `typical`)
        required: false
        schema:
          type: string
      responses:
        '200':
          description: '`code: Ok` and the matrices'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/OsrmTableResponse'
        '400':
          description: 'OSRM error codes: InvalidUrl, InvalidQuery, InvalidValue, InvalidOptions, NoSegment, TooBig'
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
        '504':
          description: Past the request deadline
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
  /v1/callback-secret:
    post:
      tags:
      - fleet
      summary: |-
        Makes a new secret for signing the tenant's job callbacks and returns it, the only time
        it is shown; callbacks delivered from now on carry `X-Ecoroute-Signature` made with it
        (`t=<unix seconds>,v1=<hex HMAC-SHA256(secret, "<t>.<body>")>`).
      operationId: rotate_callback_secret
      responses:
        '200':
          description: '`secret`: the new signing secret, shown once; `header`, `scheme`'
          content:
            application/json:
              schema:
                type: object
        '401':
          description: No or unknown API key
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '429':
          description: Over the key's rate limit (see Retry-After)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '503':
          description: The database is unavailable or read-only
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
      security:
      - bearer: []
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
    post:
      tags:
      - fleet
      summary: Stores a new driver profile of the caller's tenant.
      operationId: create_driver
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/ProfileBody'
        required: true
      responses:
        '201':
          description: 'The stored profile (ETag: its version; Location: its URL)'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/StoredProfile'
        '400':
          description: Malformed body or an invalid document (the error names the field)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '401':
          description: No or unknown API key
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '415':
          description: Body is not `application/json`
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '429':
          description: Over the key's rate limit (see Retry-After)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '503':
          description: Overloaded, or the database is unavailable or read-only (nothing was written)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
      security:
      - bearer: []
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
    put:
      tags:
      - fleet
      summary: Replaces a stored driver profile, if it is still at the version named.
      operationId: update_driver
      parameters:
      - name: id
        in: path
        description: Stored profile id
        required: true
        schema:
          type: string
      - name: If-Match
        in: header
        description: The ETag (quoted version) this update is based on; or `version` in the body
        required: false
        schema:
          type:
          - string
          - 'null'
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/ProfileBody'
        required: true
      responses:
        '200':
          description: 'The updated profile (ETag: its new version)'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/StoredProfile'
        '400':
          description: Malformed body or an invalid document
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '401':
          description: No or unknown API key
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '404':
          description: No such profile for this tenant
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '412':
          description: Someone else changed it first (VersionConflict)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '415':
          description: Body is not `application/json`
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '428':
          description: Neither If-Match nor a version was given
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '429':
          description: Over the key's rate limit (see Retry-After)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '503':
          description: Overloaded, or the database is unavailable or read-only (nothing was written)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
      security:
      - bearer: []
    delete:
      tags:
      - fleet
      summary: Deletes a stored driver profile (at the version named by `If-Match`, if any).
      operationId: delete_driver
      parameters:
      - name: id
        in: path
        description: Stored profile id
        required: true
        schema:
          type: string
      - name: If-Match
        in: header
        description: Delete only at this ETag (quoted version)
        required: false
        schema:
          type:
          - string
          - 'null'
      responses:
        '204':
          description: Deleted
        '400':
          description: If-Match is not an ETag of this API
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '401':
          description: No or unknown API key
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '404':
          description: No such profile for this tenant
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '412':
          description: It has changed since that version (VersionConflict)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '429':
          description: Over the key's rate limit (see Retry-After)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '503':
          description: Overloaded, or the database is unavailable or read-only (nothing was written)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
      security:
      - bearer: []
  /v1/drivers/{id}/calibrate:
    post:
      tags:
      - fleet
      summary: |-
        Fits the driver's A_latmax, ΔC_max, acceleration and deceleration peaks, jerk and
        easement time to a recorded drive; stores the result as the next version when the
        request names the current one.
      operationId: calibrate_driver
      parameters:
      - name: id
        in: path
        description: Stored driver id
        required: true
        schema:
          type: string
      - name: If-Match
        in: header
        description: 'Store the fit as the version after this ETag; absent: only answer it'
        required: false
        schema:
          type:
          - string
          - 'null'
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/CalibrateBody'
        required: true
      responses:
        '200':
          description: '`fit` (parameters and the data behind them), `driver` (the fitted document) and `stored` (the new profile, or null)'
          content:
            application/json:
              schema:
                type: object
        '400':
          description: A malformed recording, or one without the speed changes and corners the fit needs (the error says which)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '401':
          description: No or unknown API key
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '404':
          description: No such driver for this tenant
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '412':
          description: The driver changed since that version (VersionConflict)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '415':
          description: Body is not `application/json`
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '429':
          description: Over the key's rate limit (see Retry-After)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '503':
          description: Overloaded, or the database is unavailable or read-only (nothing was written)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
      security:
      - bearer: []
  /v1/isochrones:
    post:
      tags:
      - native
      summary: The area reachable within each budget, with battery limits along the way.
      operationId: post_isochrones
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/IsochronesRequest'
        required: true
      responses:
        '200':
          description: 'A FeatureCollection: one area per budget, then the edges'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/IsochronesResponse'
        '400':
          description: Malformed body, bad coordinate, budget or charge
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '404':
          description: Unknown vehicle or driver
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
        '422':
          description: No road within the snapping radius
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
        '504':
          description: Past the request deadline
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
  /v1/jobs:
    get:
      tags:
      - fleet
      summary: The tenant's newest jobs.
      operationId: list
      responses:
        '200':
          description: '`jobs`: the newest 100 jobs, newest first'
          content:
            application/json:
              schema:
                type: object
        '401':
          description: No or unknown API key
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '503':
          description: Overloaded, or the database is unavailable or read-only (nothing was written)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
      security:
      - bearer: []
    post:
      tags:
      - fleet
      summary: Queues a batch job; workers in any replica run it.
      description: |-
        Kinds: `routes` (`pairs` of `origin`/`destination`), `matrix` (`sources`,
        `destinations`; one result per source row), `cycles` (`traces`). `vehicle` and
        `driver` take a preset name, a stored profile id or an inline document;
        `callback_url` is POSTed the finished job's status.
      operationId: submit
      requestBody:
        description: '`kind` and that kind''s fields'
        content:
          application/json:
            schema:
              type: object
            example:
              kind: routes
              pairs:
              - destination:
                - 14.495
                - 35.905
                origin:
                - 14.5035
                - 35.8989
              vehicle: volt-2013
        required: true
      responses:
        '202':
          description: 'Queued: the job (`id`, `status`, `progress`, ...); Location: its URL'
          content:
            application/json:
              schema:
                type: object
        '400':
          description: Unknown kind, malformed or over-size request
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '401':
          description: No or unknown API key
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '404':
          description: Unknown vehicle or driver
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '415':
          description: Body is not `application/json`
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '429':
          description: Over the key's rate limit (see Retry-After)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '503':
          description: Overloaded, or the database is unavailable or read-only (nothing was written)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
      security:
      - bearer: []
  /v1/jobs/{id}:
    get:
      tags:
      - fleet
      summary: A job's status (`queued`, `running`, `done`, `failed`) and progress.
      operationId: status
      parameters:
      - name: id
        in: path
        description: Job id
        required: true
        schema:
          type: string
      responses:
        '200':
          description: '`id`, `kind`, `status`, `progress` {done, total, fraction}, `error`, `attempts`, `callback`, times, `results` URL'
          content:
            application/json:
              schema:
                type: object
        '401':
          description: No or unknown API key
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '404':
          description: No such job for this tenant
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '503':
          description: Overloaded, or the database is unavailable or read-only (nothing was written)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
      security:
      - bearer: []
  /v1/jobs/{id}/results:
    get:
      tags:
      - fleet
      summary: |-
        A page of a job's results in index order, each with the `index` of its item and its
        `result` or `error`; `next` links to the following page while more remain.
      operationId: results
      parameters:
      - name: id
        in: path
        description: Job id
        required: true
        schema:
          type: string
      - name: after
        in: query
        description: Results with an index above this one (the `next` link sets it).
        required: false
        schema:
          type: integer
          format: int64
          minimum: 0
      - name: limit
        in: query
        required: false
        schema:
          type: integer
          format: int32
          minimum: 0
      responses:
        '200':
          description: '`id`, `status`, `results` [{index, result | error}], `next`'
          content:
            application/json:
              schema:
                type: object
        '400':
          description: Bad `after` or `limit`
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '401':
          description: No or unknown API key
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '404':
          description: No such job for this tenant
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '503':
          description: Overloaded, or the database is unavailable or read-only (nothing was written)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
      security:
      - bearer: []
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
  /v1/map/roads:
    get:
      tags:
      - native
      summary: Roads inside a box, simplified for a zoom level, as GeoJSON lines.
      operationId: map_roads
      parameters:
      - name: bbox
        in: query
        description: '`min_lon,min_lat,max_lon,max_lat` in degrees.'
        required: true
        schema:
          type: string
        example: 7.40,43.72,7.44,43.75
      - name: zoom
        in: query
        description: 'The map''s zoom level, 0 to 22: which classes are drawn and how finely.'
        required: true
        schema:
          type: integer
          format: int32
          maximum: 22
          minimum: 0
        example: 15
      responses:
        '200':
          description: GeoJSON FeatureCollection of lines
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/RoadCollection'
        '400':
          description: Malformed or out-of-range bbox or zoom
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
  /v1/matrix:
    post:
      tags:
      - native
      summary: Time, distance and energy between every source and every destination.
      operationId: post_matrix
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/MatrixRequest'
        required: true
      responses:
        '200':
          description: The matrices
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/MatrixResponse'
        '400':
          description: Malformed body, bad coordinate, or over the size limit (TooBig)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '404':
          description: Unknown vehicle or driver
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
        '422':
          description: A coordinate has no road within the snapping radius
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
        '504':
          description: Past the request deadline
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
  /v1/routes:
    post:
      tags:
      - native
      summary: |-
        Ranked routes from origin to destination (through vias), each driven in simulation
        and scored.
      operationId: post_routes
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/RoutesRequest'
        required: true
      responses:
        '200':
          description: Routes, best first
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/RoutesResponse'
        '400':
          description: Malformed body, bad coordinate or parameter, or over a size limit
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '404':
          description: Unknown vehicle or driver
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
        '422':
          description: Nothing within the snapping radius, or no route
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
        '504':
          description: Past the request deadline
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
    post:
      tags:
      - fleet
      summary: Stores a new vehicle profile of the caller's tenant.
      operationId: create_vehicle
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/ProfileBody'
        required: true
      responses:
        '201':
          description: 'The stored profile (ETag: its version; Location: its URL)'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/StoredProfile'
        '400':
          description: Malformed body or an invalid document (the error names the field)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '401':
          description: No or unknown API key
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '415':
          description: Body is not `application/json`
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '429':
          description: Over the key's rate limit (see Retry-After)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '503':
          description: Overloaded, or the database is unavailable or read-only (nothing was written)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
      security:
      - bearer: []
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
    put:
      tags:
      - fleet
      summary: Replaces a stored vehicle profile, if it is still at the version named.
      operationId: update_vehicle
      parameters:
      - name: id
        in: path
        description: Stored profile id
        required: true
        schema:
          type: string
      - name: If-Match
        in: header
        description: The ETag (quoted version) this update is based on; or `version` in the body
        required: false
        schema:
          type:
          - string
          - 'null'
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/ProfileBody'
        required: true
      responses:
        '200':
          description: 'The updated profile (ETag: its new version)'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/StoredProfile'
        '400':
          description: Malformed body or an invalid document
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '401':
          description: No or unknown API key
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '404':
          description: No such profile for this tenant
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '412':
          description: Someone else changed it first (VersionConflict)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '415':
          description: Body is not `application/json`
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '428':
          description: Neither If-Match nor a version was given
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '429':
          description: Over the key's rate limit (see Retry-After)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '503':
          description: Overloaded, or the database is unavailable or read-only (nothing was written)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
      security:
      - bearer: []
    delete:
      tags:
      - fleet
      summary: Deletes a stored vehicle profile (at the version named by `If-Match`, if any).
      operationId: delete_vehicle
      parameters:
      - name: id
        in: path
        description: Stored profile id
        required: true
        schema:
          type: string
      - name: If-Match
        in: header
        description: Delete only at this ETag (quoted version)
        required: false
        schema:
          type:
          - string
          - 'null'
      responses:
        '204':
          description: Deleted
        '400':
          description: If-Match is not an ETag of this API
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '401':
          description: No or unknown API key
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '404':
          description: No such profile for this tenant
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '412':
          description: It has changed since that version (VersionConflict)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '429':
          description: Over the key's rate limit (see Retry-After)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
        '503':
          description: Overloaded, or the database is unavailable or read-only (nothing was written)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ErrorBody'
      security:
      - bearer: []
components:
  schemas:
    CalibrateBody:
      type: object
      description: A recorded drive, one value per sample in each array.
      required:
      - time_s
      - speed_mps
      properties:
        lat_accel_mps2:
          type:
          - array
          - 'null'
          items:
            type: number
            format: double
          description: Lateral acceleration (either sign); or give `yaw_rate_radps`.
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
          description: Sample times, increasing.
        version:
          type:
          - integer
          - 'null'
          format: int64
          description: 'The version to store the fit on (instead of `If-Match`); absent: do not store.'
        yaw_rate_radps:
          type:
          - array
          - 'null'
          items:
            type: number
            format: double
          description: 'Yaw rate, when no lateral acceleration was recorded: a_lat = v·ω.'
      additionalProperties: false
    ChargingSpec:
      type: object
      description: Charging options of a route request.
      required:
      - min_soc
      properties:
        max_power_kw:
          type:
          - number
          - 'null'
          format: double
          description: A cap on the charging power, kW (the station's and the car's limits apply too).
        min_soc:
          type: number
          format: double
          description: The state of charge to keep at every stop and at the destination, in [0, 1).
        target_soc:
          type:
          - number
          - 'null'
          format: double
          description: What a stop charges to at most, above `min_soc` (default 0.8).
      additionalProperties: false
    ChargingStation:
      type: object
      description: A charging station.
      required:
      - id
      - name
      - operator
      - location
      - road_location
      - power_kw
      - power_tagged
      properties:
        id:
          type: string
          description: '`node/<id>` or `way/<id>` (the OSM extract), `geojson:<id>` (a stations file).'
        location:
          type: array
          items:
            type: number
            format: double
          description: Where the station is mapped.
        name:
          type: string
        operator:
          type: string
        power_kw:
          type: number
          format: double
          description: 'The power planned with, kW: the most any socket gives, or 11 kW when untagged.'
        power_tagged:
          type: boolean
          description: 'Whether the power is tagged (false: the 11 kW assumption).'
        road_location:
          type: array
          items:
            type: number
            format: double
          description: Where the route stops for it on the road.
    ChargingStop:
      type: object
      description: A planned charging stop.
      required:
      - station
      - at_m
      - arrival_soc
      - departure_soc
      - energy_charged_wh
      - charging_time_s
      properties:
        arrival_soc:
          type: number
          format: double
        at_m:
          type: number
          format: double
          description: Metres from the route's start.
        charging_time_s:
          type: number
          format: double
        departure_soc:
          type: number
          format: double
        energy_charged_wh:
          type: number
          format: double
          description: DC energy into the battery.
        station:
          $ref: '#/components/schemas/ChargingStation'
    ChargingSummary:
      type: object
      description: What charging did on a route.
      required:
      - charging_time_s
      - driving_time_s
      - stations_considered
      - replanned
      - below_min_soc
      properties:
        below_min_soc:
          type: boolean
          description: The driven charge still dips below `min_soc` at a stop or the destination.
        charging_time_s:
          type: number
          format: double
          description: Included in the route's `duration_s`.
        driving_time_s:
          type: number
          format: double
        reason:
          type:
          - string
          - 'null'
          description: Why no plan keeps the battery above `min_soc` (the route is then the ordinary one).
        replanned:
          type: boolean
          description: |-
            The synthesized drive used more energy than planned, so the plan was made again
            with the leg energies scaled up.
        stations_considered:
          type: integer
          format: int64
          minimum: 0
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
    Corner:
      type: object
      required:
      - at_m
      - location
      - angle_deg
      - radius_m
      - speed_mps
      - source
      properties:
        angle_deg:
          type: number
          format: double
          description: 'Signed heading change: positive left, negative right.'
        at_m:
          type: number
          format: double
          description: Metres from the route's start.
        location:
          type: array
          items:
            type: number
            format: double
        radius_m:
          type: number
          format: double
        source:
          type: string
          description: '`intersection` (a turn) or `curve` (along a road).'
        speed_mps:
          type: number
          format: double
    CostWeights:
      type: object
      description: Weights of the `cost` objective; required with it.
      properties:
        price_per_kwh:
          type: number
          format: double
        price_per_litre:
          type: number
          format: double
        value_of_time_per_hour:
          type: number
          format: double
      additionalProperties: false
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
          $ref: '#/components/schemas/ErrorCode'
          description: A stable machine-readable code, e.g. `InvalidCoordinate`, `NoRoute`, `TooBig`.
        message:
          type: string
          description: What went wrong, naming the field or parameter.
    ErrorCode:
      type: string
      description: |-
        Every code an error answer can carry, serialized as its name. Native codes first, then
        those shared with OSRM (the same words mean the same things on both APIs), then OSRM's
        own. One enum, so the OpenAPI document lists exactly the codes the server sends.
      enum:
      - InvalidJson
      - InvalidParameter
      - InvalidCoordinate
      - UnsupportedMediaType
      - NotFound
      - MethodNotAllowed
      - PayloadTooLarge
      - Overloaded
      - Timeout
      - NotReady
      - Internal
      - NonFinite
      - InvalidRequest
      - UriTooLong
      - HeadersTooLarge
      - Unauthorized
      - RateLimited
      - VersionConflict
      - PreconditionRequired
      - Conflict
      - ReadOnly
      - NoSegment
      - NoRoute
      - TooBig
      - InvalidUrl
      - InvalidQuery
      - InvalidValue
      - InvalidOptions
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
    FeatureKind:
      type: string
      enum:
      - curves
      - stops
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
    Fuel:
      type: object
      required:
      - litres
      - co2_kg
      properties:
        co2_kg:
          type: number
          format: double
        litres:
          type: number
          format: double
    Geometry:
      oneOf:
      - $ref: '#/components/schemas/LineString'
      - type: string
      description: 'A route geometry: a GeoJSON LineString, or a `polyline6` string.'
    GeometryFormat:
      type: string
      description: How the route geometry is returned.
      enum:
      - geojson
      - polyline6
      - none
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
    IncludeSpec:
      type: object
      description: What to include in each route.
      properties:
        annotations:
          type: boolean
          description: Per-segment distance, duration and speed in each leg.
          default: false
        breakdown:
          type: boolean
          description: DC energy by cause.
          default: true
        corners:
          type: boolean
          description: The corners with their positions, angles, radii and speeds.
          default: true
        geometry:
          $ref: '#/components/schemas/GeometryFormat'
          default: geojson
        speed_profile:
          type: boolean
          description: |-
            Samples (t, s, v) of the synthesized speed profile, and the road profile (speed
            limit and height over distance) to read them against.
          default: false
        steps:
          type: boolean
          description: Turn-by-turn steps in each leg (OSRM's maneuvers, with each step's energy).
          default: false
        stops:
          type: boolean
          description: The stops with their positions, kinds and probabilities.
          default: true
      additionalProperties: false
    IsochroneFeature:
      type: object
      required:
      - type
      - geometry
      - properties
      properties:
        geometry:
          $ref: '#/components/schemas/IsochroneGeometry'
        properties:
          $ref: '#/components/schemas/IsochroneProperties'
        type:
          type: string
          description: Always `Feature`.
    IsochroneGeometry:
      type: object
      description: |-
        A GeoJSON geometry: the budget's `Polygon` (one outer ring, `[lon, lat]`; no
        coordinates when fewer than three points are reached) or an edge's `LineString`.
      required:
      - type
      - coordinates
      properties:
        coordinates:
          type: object
          description: 'Polygon: rings of points; LineString: points.'
        type:
          type: string
          description: '`Polygon` or `LineString`.'
    IsochroneProperties:
      type: object
      description: A budget's area, or (with `include_edges`) a reached edge.
      required:
      - kind
      properties:
        area_km2:
          type:
          - number
          - 'null'
          format: double
          description: The area's geodesic area.
        budget_s:
          type:
          - number
          - 'null'
          format: double
          description: The area's time budget.
        budget_wh:
          type:
          - number
          - 'null'
          format: double
          description: The area's energy budget.
        duration_s:
          type:
          - number
          - 'null'
          format: double
          description: Time at the edge's end along that path.
        edge:
          type:
          - integer
          - 'null'
          format: int64
          description: An edge's id in the graph.
          minimum: 0
        energy_wh:
          type:
          - number
          - 'null'
          format: double
          description: Least energy spent at the edge's end (negative after a descent), Wh.
        kind:
          type: string
          description: '`area` or `edge`.'
        reachable_edges:
          type:
          - integer
          - 'null'
          format: int64
          description: Directed road edges driven whole within the budget.
          minimum: 0
        soc:
          type:
          - number
          - 'null'
          format: double
          description: State of charge at the edge's end (battery cars).
    IsochronesRequest:
      type: object
      required:
      - origin
      properties:
        budgets_s:
          type: array
          items:
            type: number
            format: double
          description: Time budgets (s), along the fastest paths the battery completes.
        budgets_wh:
          type: array
          items:
            type: number
            format: double
          description: |-
            Energy budgets (Wh of battery, or of fuel for a combustion car). With neither
            list, a battery car gets one budget: its charge down to `min_soc`.
        departure_soc:
          type:
          - number
          - 'null'
          format: double
          description: 'State of charge at departure, 0 to 1 (default: the vehicle''s).'
        driver:
          oneOf:
          - $ref: '#/components/schemas/ProfileRef'
          - type: 'null'
        include_edges:
          type: boolean
          description: Also return each reached road edge as a LineString with its energy to reach.
        min_soc:
          type:
          - number
          - 'null'
          format: double
          description: The state of charge may not drop below this anywhere on the way (default 0).
        origin:
          type: array
          items:
            type: number
            format: double
        signals:
          $ref: '#/components/schemas/SignalsName'
        snap_radius_m:
          type:
          - number
          - 'null'
          format: double
        stop_probability:
          type:
          - number
          - 'null'
          format: double
        vehicle:
          oneOf:
          - $ref: '#/components/schemas/ProfileRef'
            description: Preset name (default `volt-2013`), stored profile id, or inline parameters.
          - type: 'null'
      additionalProperties: false
      example:
        budgets_s:
        - 600
        budgets_wh:
        - 500
        - 1000
        - 2000
        departure_soc: 0.5
        driver: typical
        origin:
        - 14.5146
        - 35.8989
        vehicle: volt-2013
    IsochronesResponse:
      type: object
      description: |-
        One `area` feature per budget (energy budgets first, in the request's order, then
        time budgets), then the `edge` features.
      required:
      - type
      - features
      - origin
      properties:
        departure_soc:
          type:
          - number
          - 'null'
          format: double
          description: The departure charge used (battery cars).
        features:
          type: array
          items:
            $ref: '#/components/schemas/IsochroneFeature'
        origin:
          $ref: '#/components/schemas/Waypoint'
          description: Where the origin snapped.
        type:
          type: string
          description: Always `FeatureCollection`.
    Leg:
      type: object
      required:
      - distance_m
      - duration_s
      - energy_wh
      properties:
        annotations:
          type:
          - array
          - 'null'
          items:
            $ref: '#/components/schemas/SegmentAnnotation'
          description: One per geometry segment, with `include.annotations`.
        distance_m:
          type: number
          format: double
        duration_s:
          type: number
          format: double
        energy_wh:
          type: number
          format: double
        osm_node_ids:
          type:
          - array
          - 'null'
          items:
            type: integer
            format: int64
          description: |-
            With `include.annotations`: the OSM node id of every geometry point of the leg
            (one more than `annotations`; a snapped waypoint between nodes stands for the node
            before it at the start and after it at the end).
        steps:
          type:
          - array
          - 'null'
          items:
            $ref: '#/components/schemas/Step'
          description: 'With `include.steps`: from the depart to the arrive, each with its maneuver.'
    LineString:
      type: object
      description: A GeoJSON LineString of `[lon, lat]` points.
      required:
      - type
      - coordinates
      properties:
        coordinates:
          type: array
          items:
            type: array
            items:
              type: number
              format: double
        type:
          type: string
          description: Always `LineString`.
    Maneuver:
      type: object
      description: What the driver does where a step starts (OSRM's maneuver).
      required:
      - location
      - type
      - bearing_before
      - bearing_after
      properties:
        bearing_after:
          type: number
          format: double
        bearing_before:
          type: number
          format: double
        exit:
          type:
          - integer
          - 'null'
          format: int32
          description: The exit taken at a roundabout or rotary.
          minimum: 0
        location:
          type: array
          items:
            type: number
            format: double
        modifier:
          type:
          - string
          - 'null'
        type:
          type: string
          description: |-
            `depart`, `arrive`, `turn`, `new name`, `continue`, `merge`, `on ramp`, `off ramp`,
            `fork`, `end of road`, `roundabout`, `rotary`, `roundabout turn`, `exit roundabout`, `exit rotary`,
            `notification`.
    MatrixRequest:
      type: object
      required:
      - sources
      properties:
        avoid:
          type: array
          items:
            type: string
          description: |-
            Road classes to keep off, as on `/v1/routes`: any of `toll`, `motorway`, `ferry`.
            No point snaps to them and no path (nor the `reachable` search) uses them.
        departure_soc:
          type:
          - number
          - 'null'
          format: double
          description: |-
            With a battery car: the charge at departure, 0 to 1; the answer then says which
            destinations the battery reaches (`reachable`).
        destinations:
          type:
          - array
          - 'null'
          items:
            type: array
            items:
              type: number
              format: double
          description: '`[lon, lat]` of each destination; the sources when absent.'
        driver:
          oneOf:
          - $ref: '#/components/schemas/ProfileRef'
          - type: 'null'
        snap_radius_m:
          type:
          - number
          - 'null'
          format: double
        sources:
          type: array
          items:
            type: array
            items:
              type: number
              format: double
          description: '`[lon, lat]` of each source.'
        vehicle:
          oneOf:
          - $ref: '#/components/schemas/ProfileRef'
          - type: 'null'
      additionalProperties: false
      example:
        destinations:
        - - 14.495
          - 35.905
        sources:
        - - 14.5035
          - 35.8989
        - - 14.486
          - 35.911
        vehicle: volt-2013
    MatrixResponse:
      type: object
      description: |-
        `x[i][j]` from source `i` to destination `j` along the time-fastest path; `null`
        where there is no path. Energy is the sum of the precomputed edge energy weights of
        that path (straight road, corner and stop penalties), not a full synthesis.
      required:
      - durations_s
      - distances_m
      - energies_wh
      - sources
      - destinations
      properties:
        destinations:
          type: array
          items:
            $ref: '#/components/schemas/Waypoint'
        distances_m:
          type: array
          items:
            type: array
            items:
              type:
              - number
              - 'null'
              format: double
        durations_s:
          type: array
          items:
            type: array
            items:
              type:
              - number
              - 'null'
              format: double
        energies_wh:
          type: array
          items:
            type: array
            items:
              type:
              - number
              - 'null'
              format: double
        reachable:
          type:
          - array
          - 'null'
          items:
            type: array
            items:
              type: boolean
          description: |-
            With `departure_soc` (battery cars): whether some path gets there with the
            battery above empty all the way (the least-energy path, regen capped at full,
            which need not be the fastest path the other matrices follow).
        sources:
          type: array
          items:
            $ref: '#/components/schemas/Waypoint'
    ObjectiveName:
      type: string
      description: What "best" means.
      enum:
      - energy
      - time
      - distance
      - cost
    OsrmAnnotation:
      type: object
      description: Per geometry segment of a leg, with `annotations=...`.
      properties:
        distance:
          type:
          - array
          - 'null'
          items:
            type: number
            format: double
        duration:
          type:
          - array
          - 'null'
          items:
            type: number
            format: double
        nodes:
          type:
          - array
          - 'null'
          items:
            type: integer
            format: int64
          description: |-
            The OSM node id of every geometry point of the leg (one more than the segments);
            a snapped waypoint between nodes stands for the node before it at the start and
            the node after it at the end, as osrm-routed reports them.
        speed:
          type:
          - array
          - 'null'
          items:
            type: number
            format: double
        weight:
          type:
          - array
          - 'null'
          items:
            type: number
            format: double
          description: The route's `weight_name` per segment (duration or distance).
    OsrmGeometry:
      oneOf:
      - type: string
      - $ref: '#/components/schemas/OsrmLineString'
      description: '`geometries=polyline|polyline6` give a string, `geojson` a LineString.'
    OsrmIntersection:
      type: object
      description: A node a step passes, with every road there.
      required:
      - location
      - bearings
      - entry
      properties:
        bearings:
          type: array
          items:
            type: integer
            format: int32
            minimum: 0
          description: Bearings of the roads at the node, ascending, degrees clockwise from north.
        entry:
          type: array
          items:
            type: boolean
          description: Whether the road of the same index may be entered.
        in:
          type:
          - integer
          - 'null'
          description: Index into `bearings` of the road arrived on (absent at a departure).
          minimum: 0
        lanes:
          type:
          - array
          - 'null'
          items:
            $ref: '#/components/schemas/OsrmLane'
          description: Where `turn:lanes` is tagged on the road arrived on.
        location:
          type: array
          items:
            type: number
            format: double
        out:
          type:
          - integer
          - 'null'
          description: Index into `bearings` of the road left on (absent at an arrival).
          minimum: 0
    OsrmLane:
      type: object
      description: A lane at an intersection (from `turn:lanes`), left to right.
      required:
      - indications
      - valid
      properties:
        indications:
          type: array
          items:
            type: string
          description: '`left`, `slight_left`, `through`, `right`, ... or `none`.'
        valid:
          type: boolean
          description: Whether the lane leads where the route goes.
    OsrmLeg:
      type: object
      required:
      - steps
      - weight
      - summary
      - duration
      - distance
      - energy_wh
      properties:
        annotation:
          oneOf:
          - $ref: '#/components/schemas/OsrmAnnotation'
          - type: 'null'
        distance:
          type: number
          format: double
        duration:
          type: number
          format: double
        energy_wh:
          type: number
          format: double
          description: DC energy of the leg (Wh), ecoroute's addition.
        steps:
          type: array
          items:
            $ref: '#/components/schemas/OsrmStep'
          description: With `steps=true` the turn-by-turn steps, else empty.
        summary:
          type: string
        weight:
          type: number
          format: double
    OsrmLineString:
      type: object
      description: A GeoJSON LineString.
      required:
      - coordinates
      - type
      properties:
        coordinates:
          type: array
          items:
            type: array
            items:
              type: number
              format: double
        type:
          type: string
          description: Always `LineString`.
    OsrmManeuver:
      type: object
      required:
      - location
      - bearing_before
      - bearing_after
      - type
      properties:
        bearing_after:
          type: number
          format: double
        bearing_before:
          type: number
          format: double
        exit:
          type:
          - integer
          - 'null'
          format: int32
          description: The exit taken, on `roundabout` and `rotary` maneuvers.
          minimum: 0
        location:
          type: array
          items:
            type: number
            format: double
        modifier:
          type:
          - string
          - 'null'
          description: |-
            `uturn`, `sharp right`, `right`, `slight right`, `straight`, `slight left`, `left`,
            `sharp left`.
        type:
          type: string
          description: |-
            `depart`, `arrive`, `turn`, `new name`, `continue`, `merge`, `on ramp`, `off ramp`,
            `fork`, `end of road`, `roundabout`, `rotary`, `roundabout turn`, `exit roundabout`, `exit rotary`,
            `notification`.
    OsrmNearestResponse:
      type: object
      required:
      - code
      - waypoints
      properties:
        code:
          type: string
        waypoints:
          type: array
          items:
            $ref: '#/components/schemas/OsrmNearestWaypoint'
    OsrmNearestWaypoint:
      type: object
      description: 'A `/nearest` answer: the waypoint and the OSM ids of the road segment''s two ends.'
      required:
      - nodes
      - hint
      - location
      - name
      - distance
      properties:
        distance:
          type: number
          format: double
        hint:
          type: string
        location:
          type: array
          items:
            type: number
            format: double
        name:
          type: string
        nodes:
          type: array
          items:
            type: integer
            format: int64
    OsrmRoute:
      type: object
      required:
      - legs
      - weight_name
      - weight
      - duration
      - distance
      - energy_wh
      - ac_energy_wh
      properties:
        ac_energy_wh:
          type: number
          format: double
          description: AC (wall) energy; 0 for a combustion car.
        distance:
          type: number
          format: double
        duration:
          type: number
          format: double
        energy_wh:
          type: number
          format: double
          description: DC energy at the battery (fuel energy for a combustion car), ecoroute's addition.
        geometry:
          oneOf:
          - $ref: '#/components/schemas/OsrmGeometry'
            description: Absent with `overview=false`.
          - type: 'null'
        legs:
          type: array
          items:
            $ref: '#/components/schemas/OsrmLeg'
        weight:
          type: number
          format: double
          description: 'The objective''s value: Wh, s, m or money.'
        weight_name:
          type: string
          description: 'The ranking objective: `energy`, `duration`, `distance` or `cost`.'
    OsrmRouteResponse:
      type: object
      required:
      - code
      - routes
      properties:
        code:
          type: string
          description: '`Ok`.'
        routes:
          type: array
          items:
            $ref: '#/components/schemas/OsrmRoute'
          description: |-
            Best first by `objective` (default `energy`: the least-energy route comes first;
            `objective=time` gives OSRM's own order, fastest first).
        waypoints:
          type:
          - array
          - 'null'
          items:
            $ref: '#/components/schemas/OsrmWaypoint'
    OsrmStep:
      type: object
      description: 'One turn-by-turn step (`steps=true`): from its maneuver to the next one.'
      required:
      - geometry
      - maneuver
      - mode
      - driving_side
      - name
      - intersections
      - weight
      - duration
      - distance
      - energy_wh
      properties:
        destinations:
          type:
          - string
          - 'null'
        distance:
          type: number
          format: double
        driving_side:
          type: string
          description: '`left` in countries that drive on the left (Malta), else `right`.'
        duration:
          type: number
          format: double
          description: The synthesized drive's time over the step (the steps add up to the leg).
        energy_wh:
          type: number
          format: double
          description: DC energy over the step (Wh), ecoroute's addition.
        exits:
          type:
          - string
          - 'null'
        geometry:
          type: object
          description: In the requested `geometries` format.
        intersections:
          type: array
          items:
            $ref: '#/components/schemas/OsrmIntersection'
        maneuver:
          $ref: '#/components/schemas/OsrmManeuver'
        mode:
          type: string
          description: '`driving`, or `ferry` on a crossing.'
        name:
          type: string
        ref:
          type:
          - string
          - 'null'
        weight:
          type: number
          format: double
    OsrmTableResponse:
      type: object
      description: |-
        `durations[i][j]` from source `i` to destination `j` along the time-fastest path, `null`
        where there is none; `distances` that path's length; `energies` (with
        `annotations=energy`) the precomputed edge energy along it, in Wh.
      required:
      - code
      properties:
        code:
          type: string
        destinations:
          type:
          - array
          - 'null'
          items:
            $ref: '#/components/schemas/OsrmWaypoint'
        distances:
          type:
          - array
          - 'null'
          items:
            type: array
            items:
              type:
              - number
              - 'null'
              format: double
        durations:
          type:
          - array
          - 'null'
          items:
            type: array
            items:
              type:
              - number
              - 'null'
              format: double
        energies:
          type:
          - array
          - 'null'
          items:
            type: array
            items:
              type:
              - number
              - 'null'
              format: double
        sources:
          type:
          - array
          - 'null'
          items:
            $ref: '#/components/schemas/OsrmWaypoint'
    OsrmWaypoint:
      type: object
      description: |-
        A coordinate snapped to the road network. ecoroute issues no hints (`hint` is empty)
        and knows no street names (`name` is empty).
      required:
      - hint
      - location
      - name
      - distance
      properties:
        distance:
          type: number
          format: double
          description: Metres from the input coordinate to `location`.
        hint:
          type: string
        location:
          type: array
          items:
            type: number
            format: double
          description: '`[lon, lat]` on the road.'
        name:
          type: string
    OverLimitStretch:
      type: object
      required:
      - from_m
      - to_m
      - duration_s
      properties:
        duration_s:
          type: number
          format: double
        from_m:
          type: number
          format: double
        to_m:
          type: number
          format: double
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
    PowertrainLimits:
      type: object
      description: Where a route's synthesized drive asks more torque or power than the vehicle has.
      required:
      - over_limit_s
      - over_limit_m
      - stretch_count
      - stretches
      properties:
        over_limit_m:
          type: number
          format: double
        over_limit_s:
          type: number
          format: double
          description: Seconds of driving over the limits, and the road they cover (m).
        stretch_count:
          type: integer
          format: int64
          description: Stretches over the limits (consecutive steps make one).
          minimum: 0
        stretches:
          type: array
          items:
            $ref: '#/components/schemas/OverLimitStretch'
          description: The first 20 stretches, metres from the route's start.
    ProfileBody:
      type: object
      description: |-
        What `POST` and `PUT` take: a name and the profile document (what `GET` answers
        posts back as it is).
      required:
      - name
      - document
      properties:
        created_ms:
          type:
          - integer
          - 'null'
          format: int64
          description: As a stored profile's answer carries them; ignored.
        document:
          type: object
          description: A `powertrain::Vehicle` or `synth::Driver` document, validated like a preset.
        id:
          type:
          - string
          - 'null'
          description: As `GET` returns it; accepted so that a GET answer posts back, then ignored.
        name:
          type: string
        preset:
          type:
          - boolean
          - 'null'
          description: As `GET` returns it; ignored (what is stored is never a preset).
        updated_ms:
          type:
          - integer
          - 'null'
          format: int64
        version:
          type:
          - integer
          - 'null'
          format: int64
          description: 'For `PUT`: the version this update is based on (instead of `If-Match`).'
      additionalProperties: false
      example:
        document:
          a_lat_max_mps2: 2.8
          accel_peak_mps2: 1.6
          decel_peak_mps2: 1.8
          delta_c_max_per_km: 2.0
          easement_time_s: 2.2
          jerk_mps3: 0.9
        name: night shift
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
        version:
          type:
          - integer
          - 'null'
          format: int64
          description: A stored profile's version (also its `ETag`, quoted); absent for presets.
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
    ProfileSample:
      type: object
      description: |-
        One sample of the synthesized drive. With `grade` and `lat_accel_mps2`, the samples
        re-simulate (`ecoroute cycle`, columns `time_s,speed_mps,grade,lat_accel_mps2`) to
        `speed_profile_energy_wh`, within 0.5 % at a 0.1 s interval.
      required:
      - t_s
      - s_m
      - v_mps
      properties:
        curvature_per_m:
          type: number
          format: double
          description: Curvature of the path driven, 1/m.
        grade:
          type: number
          format: double
          description: Rise over run of the road at the sample.
        lat_accel_mps2:
          type: number
          format: double
          description: Lateral acceleration at the sample (curvature × v²), m/s².
        power_w:
          type: number
          format: double
          description: |-
            Power drawn from the battery (or the fuel's power) over the step ending here, W;
            negative while regen charges.
        s_m:
          type: number
          format: double
        t_s:
          type: number
          format: double
        v_mps:
          type: number
          format: double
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
    RoadCollection:
      type: object
      required:
      - type
      - features
      - truncated
      - zoom
      properties:
        features:
          type: array
          items:
            $ref: '#/components/schemas/RoadFeature'
        truncated:
          type: boolean
          description: True when the box held more roads than the server's feature limit.
        type:
          type: string
          description: Always `FeatureCollection`.
        zoom:
          type: integer
          format: int32
          description: The zoom the roads were chosen and simplified for.
          minimum: 0
    RoadFeature:
      type: object
      required:
      - type
      - geometry
      - properties
      properties:
        geometry:
          $ref: '#/components/schemas/LineString'
        properties:
          $ref: '#/components/schemas/RoadProperties'
        type:
          type: string
          description: Always `Feature`.
    RoadProfilePoint:
      type: object
      description: 'The road at a point along the route: its limit up to the next point and its height.'
      required:
      - s_m
      - speed_limit_mps
      properties:
        elevation_m:
          type:
          - number
          - 'null'
          format: double
          description: |-
            Height of the road (SRTM, smoothed along the road); null on a graph built
            without elevation.
        s_m:
          type: number
          format: double
          description: Metres from the route's start, as the speed profile's `s_m`.
        speed_limit_mps:
          type: number
          format: double
          description: The speed limit (the graph's speed for the road) from here to the next point.
    RoadProperties:
      type: object
      required:
      - class
      - oneway
      - bridge
      - tunnel
      - edge
      - way_id
      - speed_kmh
      properties:
        bridge:
          type: boolean
        class:
          type: string
          description: OSM highway class (`primary`, `residential`, ...) or `ferry`.
        edge:
          type: integer
          format: int32
          description: The directed edge drawn (for a two-way road, one of its two).
          minimum: 0
        oneway:
          type: boolean
          description: Drivable one way only, along the line's direction.
        speed_kmh:
          type: number
          format: double
          description: Speed the graph gives the road.
        tunnel:
          type: boolean
        way_id:
          type: integer
          format: int64
    Route:
      type: object
      description: One ranked route.
      required:
      - rank
      - kinds
      - distance_m
      - duration_s
      - energy_wh
      - ac_energy_wh
      - wh_per_km
      - stops_count
      - corners_count
      - savings_vs_fastest
      - objective_cost
      - legs
      properties:
        ac_energy_wh:
          type: number
          format: double
          description: AC (wall) energy; 0 for a combustion car.
        arrival_soc:
          type:
          - number
          - 'null'
          format: double
          description: State of charge at arrival (battery cars); 0 when the battery runs empty on the way.
        breakdown:
          type:
          - object
          - 'null'
          description: |-
            DC energy by cause (Wh), summing to `energy_wh` plus the battery's internal loss.
            `regen_recovered_wh` (negative) is the kinetic energy the motor took back at the
            wheels while braking (what `inertia_wh` had paid for it); the energy that reached
            the battery is `regen_to_battery_wh`.
          additionalProperties:
            type: number
            format: double
          propertyNames:
            type: string
        charging:
          oneOf:
          - $ref: '#/components/schemas/ChargingSummary'
          - type: 'null'
        charging_stops:
          type:
          - array
          - 'null'
          items:
            $ref: '#/components/schemas/ChargingStop'
          description: 'With `charging`: the stops, in order (empty when none is needed or no plan exists).'
        corner_energy_wh:
          type:
          - number
          - 'null'
          format: double
        corner_time_s:
          type:
          - number
          - 'null'
          format: double
          description: |-
            Time and energy the corners add against the same drive without them (with
            `include.breakdown`: it takes a second synthesis without the corners).
        corners:
          type:
          - array
          - 'null'
          items:
            $ref: '#/components/schemas/Corner'
        corners_count:
          type: integer
          format: int64
          minimum: 0
        distance_m:
          type: number
          format: double
        duration_s:
          type: number
          format: double
        empty_at_m:
          type:
          - number
          - 'null'
          format: double
          description: Metres from the start where the battery runs empty, on a route it cannot complete.
        energy_wh:
          type: number
          format: double
          description: DC energy at the battery (fuel energy for a combustion car).
        feasible:
          type: boolean
          description: |-
            False when the battery cannot complete the route (see `empty_at_m`); always true
            for a combustion car.
        fuel:
          oneOf:
          - $ref: '#/components/schemas/Fuel'
          - type: 'null'
        geometry:
          oneOf:
          - $ref: '#/components/schemas/Geometry'
          - type: 'null'
        kinds:
          type: array
          items:
            type: string
          description: 'The searches that found it: `fastest`, `shortest`, `energy`, `cost`, `alternative`.'
        legs:
          type: array
          items:
            $ref: '#/components/schemas/Leg'
        min_soc:
          type:
          - number
          - 'null'
          format: double
          description: Lowest state of charge along the drive (battery cars) and where it is.
        min_soc_at_m:
          type:
          - number
          - 'null'
          format: double
        objective_cost:
          type: number
          format: double
          description: 'The objective''s value: Wh, s, m or money.'
        powertrain_limits:
          $ref: '#/components/schemas/PowertrainLimits'
          description: |-
            Where the drive asks more torque or power than the vehicle has (steep climbs, hard
            accelerations uphill): the energy there is computed as asked, so a route with
            stretches here is one the car drives more slowly than synthesized.
        rank:
          type: integer
          format: int32
          description: 1 for the best by the objective.
          minimum: 0
        regen_to_battery_wh:
          type: number
          format: double
          description: |-
            Electrical energy regenerative braking returned to the battery, after the motor's
            losses (Wh; 0 for a combustion car).
        regen_wasted_wh:
          type:
          - number
          - 'null'
          format: double
          description: Regen energy a full battery could not take on a descent (Wh; battery cars).
        road_profile:
          type:
          - array
          - 'null'
          items:
            $ref: '#/components/schemas/RoadProfilePoint'
          description: 'With `include.speed_profile`: one point per road vertex along the route.'
        savings_vs_fastest:
          $ref: '#/components/schemas/Savings'
        soc_profile:
          type:
          - array
          - 'null'
          items:
            $ref: '#/components/schemas/SocSample'
          description: |-
            With `include.speed_profile`, battery cars: the state of charge every 100 m (and
            at the end, or where the battery runs empty).
        speed_profile:
          type:
          - array
          - 'null'
          items:
            $ref: '#/components/schemas/ProfileSample'
        speed_profile_duration_s:
          type:
          - number
          - 'null'
          format: double
        speed_profile_energy_wh:
          type:
          - number
          - 'null'
          format: double
          description: |-
            With `include.speed_profile`: the energy (Wh, as `energy_wh`) and time of the
            drive the profile shows, and which drive that is: `as_scored` (the route's own
            figures), or under `signals: expected`, whose figures mix stopping and passing,
            `stop_at_signals` (stop probability ≥ 0.5) or `pass_signals`.
        speed_profile_signals:
          type:
          - string
          - 'null'
        stops:
          type:
          - array
          - 'null'
          items:
            $ref: '#/components/schemas/Stop'
        stops_count:
          type: number
          format: double
          description: Expected number of stops (signals weighted by their stop probability).
        wh_per_km:
          type: number
          format: double
    RoutesRequest:
      type: object
      description: A route request. Coordinates are `[lon, lat]`.
      required:
      - origin
      - destination
      properties:
        alternatives:
          type: integer
          format: int32
          description: Alternatives wanted besides the best route.
          minimum: 0
        avoid:
          type: array
          items:
            type: string
          description: 'Road classes to keep off: any of `toll`, `motorway`, `ferry` (OSRM''s `exclude`).'
        charging:
          oneOf:
          - $ref: '#/components/schemas/ChargingSpec'
            description: |-
              Plan the charging stops the trip needs (battery cars): one route, least total time
              (driving plus charging), with `charging_stops`.
          - type: 'null'
        departure_soc:
          type:
          - number
          - 'null'
          format: double
          description: 'State of charge at departure, 0 to 1 (default: the vehicle''s).'
        destination:
          type: array
          items:
            type: number
            format: double
        driver:
          oneOf:
          - $ref: '#/components/schemas/ProfileRef'
            description: Preset name (default `typical`), stored profile id, or inline parameters.
          - type: 'null'
        include:
          $ref: '#/components/schemas/IncludeSpec'
        objective:
          $ref: '#/components/schemas/ObjectiveName'
        origin:
          type: array
          items:
            type: number
            format: double
        signals:
          $ref: '#/components/schemas/SignalsName'
        snap_radius_m:
          type:
          - number
          - 'null'
          format: double
          description: 'How far a coordinate may be from a road (default: the server''s).'
        speed_profile_interval_s:
          type:
          - number
          - 'null'
          format: double
          description: Sample interval of `include.speed_profile`, seconds (default 1, 0.1 to 10).
        stop_probability:
          type:
          - number
          - 'null'
          format: double
          description: Stop probability at a signal under `expected` (default 0.5).
        vehicle:
          oneOf:
          - $ref: '#/components/schemas/ProfileRef'
            description: Preset name (default `volt-2013`), stored profile id, or inline parameters.
          - type: 'null'
        vias:
          type: array
          items:
            type: array
            items:
              type: number
              format: double
          description: Points to pass through in order (the drive stops at each).
        weights:
          oneOf:
          - $ref: '#/components/schemas/CostWeights'
          - type: 'null'
      additionalProperties: false
      example:
        alternatives: 2
        destination:
        - 14.486
        - 35.911
        driver: typical
        objective: energy
        origin:
        - 14.5035
        - 35.8989
        vehicle: volt-2013
    RoutesResponse:
      type: object
      required:
      - objective
      - routes
      - waypoints
      properties:
        objective:
          $ref: '#/components/schemas/ObjectiveName'
        routes:
          type: array
          items:
            $ref: '#/components/schemas/Route'
          description: Best first.
        waypoints:
          type: array
          items:
            $ref: '#/components/schemas/Waypoint'
    Savings:
      type: object
      required:
      - energy_wh
      - duration_s
      - energy_percent
      properties:
        duration_s:
          type: number
          format: double
          description: 'Time saved against the fastest (negative: slower).'
        energy_percent:
          type: number
          format: double
        energy_wh:
          type: number
          format: double
          description: 'Energy saved against the fastest candidate (negative: this route uses more).'
    SegmentAnnotation:
      type: object
      required:
      - distance_m
      - duration_s
      - speed_mps
      properties:
        distance_m:
          type: number
          format: double
        duration_s:
          type: number
          format: double
        speed_mps:
          type: number
          format: double
    SignalsName:
      type: string
      description: How traffic signals are treated.
      enum:
      - worst
      - best
      - expected
    SocSample:
      type: object
      description: The state of charge at a point along the route.
      required:
      - s_m
      - soc
      properties:
        s_m:
          type: number
          format: double
          description: Metres from the route's start.
        soc:
          type: number
          format: double
    Step:
      type: object
      description: |-
        One turn-by-turn step: from its maneuver to the next one. Durations are the
        synthesized drive's, so a leg's steps add up to the leg.
      required:
      - distance_m
      - duration_s
      - energy_wh
      - name
      - mode
      - maneuver
      properties:
        destinations:
          type: string
        distance_m:
          type: number
          format: double
        duration_s:
          type: number
          format: double
        energy_wh:
          type: number
          format: double
        exits:
          type: string
        geometry:
          oneOf:
          - $ref: '#/components/schemas/Geometry'
            description: In `include.geometry`'s format; absent with `none`.
          - type: 'null'
        maneuver:
          $ref: '#/components/schemas/Maneuver'
        mode:
          type: string
          description: '`driving` or `ferry`.'
        name:
          type: string
        ref:
          type: string
    Stop:
      type: object
      required:
      - at_m
      - location
      - kind
      - stop_probability
      properties:
        at_m:
          type: number
          format: double
        kind:
          type: string
          description: '`stop`, `give_way`, `traffic_signals`, ... or `waypoint` (a via).'
        location:
          type: array
          items:
            type: number
            format: double
        stop_probability:
          type: number
          format: double
          description: |-
            1 for stop signs and vias, the signal policy's for signals, 0 for `give_way`,
            `mini_roundabout` and `level_crossing` (a slow zone to 15 km/h over 10 m).
    StoredProfile:
      type: object
      description: A stored profile as the API shows it.
      required:
      - id
      - name
      - preset
      - version
      - document
      - created_ms
      - updated_ms
      properties:
        created_ms:
          type: integer
          format: int64
        document:
          type: object
        id:
          type: string
        name:
          type: string
        preset:
          type: boolean
        updated_ms:
          type: integer
          format: int64
        version:
          type: integer
          format: int64
    Waypoint:
      type: object
      description: Where an input coordinate landed on the road network.
      required:
      - input
      - location
      - distance_m
      properties:
        distance_m:
          type: number
          format: double
        input:
          type: array
          items:
            type: number
            format: double
        location:
          type: array
          items:
            type: number
            format: double
  securitySchemes:
    bearer:
      type: http
      scheme: bearer
      description: An API key from `ecoroute keys create --tenant NAME`
tags:
- name: native
  description: ecoroute's own JSON API
- name: osrm
  description: OSRM-compatible endpoints
- name: fleet
  description: 'Stored profiles and batch jobs of a tenant (`Authorization: Bearer KEY`)'
- name: ops
  description: Health, readiness and metrics
