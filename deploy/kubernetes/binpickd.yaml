# binpickd replicas: a Deployment (stateless: every replica serves the same answers from the shared PostgreSQL), a
# headless Service for client-side balancing (clients use dns:///binpickd.<namespace>.svc.cluster.local:50051 and
# balance over every ready pod with round_robin; the Service only publishes ready pods' addresses) and a
# PodDisruptionBudget so a node drain never takes more than one replica at a time.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: binpickd
  labels:
    app.kubernetes.io/name: binpickd
    app.kubernetes.io/part-of: binpick
spec:
  replicas: 3
  selector:
    matchLabels:
      app.kubernetes.io/name: binpickd
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxUnavailable: 0
      maxSurge: 1
  template:
    metadata:
      labels:
        app.kubernetes.io/name: binpickd
        app.kubernetes.io/part-of: binpick
    spec:
      # SIGTERM -> NOT_SERVING at once, calls in flight get BINPICK_DRAIN_GRACE_S; the kubelet's SIGKILL only after
      # this.
      terminationGracePeriodSeconds: 20
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
      containers:
        - name: binpickd
          image: binpick:latest
          ports:
            - name: grpc
              containerPort: 50051
          env:
            - name: BINPICK_LISTEN
              value: "0.0.0.0:50051"
            - name: BINPICK_DB
              valueFrom:
                secretKeyRef:
                  name: binpick
                  key: database-url
            - name: BINPICK_ADMIN_TOKEN
              valueFrom:
                secretKeyRef:
                  name: binpick
                  key: admin-token
            - name: BINPICK_DRAIN_GRACE_S
              value: "10"
            - name: BINPICK_MAX_CONNECTION_AGE_S
              value: "300"
            - name: BINPICK_MAX_MESSAGE_MIB
              value: "256"
          # Native gRPC probes (grpc.health.v1). Ready: the empty service name, SERVING only while the database
          # answers and the pod is not draining. Alive: "liveness", SERVING while the process serves at all (a
          # database outage must not restart every pod).
          readinessProbe:
            grpc:
              port: 50051
            periodSeconds: 2
            failureThreshold: 1
          livenessProbe:
            grpc:
              port: 50051
              service: liveness
            initialDelaySeconds: 10
            periodSeconds: 10
            failureThreshold: 3
          resources:
            requests:
              cpu: "1"
              memory: 1Gi
            limits:
              memory: 4Gi
---
apiVersion: v1
kind: Service
metadata:
  name: binpickd
  labels:
    app.kubernetes.io/name: binpickd
    app.kubernetes.io/part-of: binpick
spec:
  clusterIP: None
  selector:
    app.kubernetes.io/name: binpickd
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
---
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: binpickd
  labels:
    app.kubernetes.io/name: binpickd
    app.kubernetes.io/part-of: binpick
spec:
  minAvailable: 2
  selector:
    matchLabels:
      app.kubernetes.io/name: binpickd
