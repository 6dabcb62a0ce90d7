# ShipLab on Kubernetes: a Deployment of the image behind a Service, talking to a PostgreSQL and a
# Redis you already run (managed or in-cluster). Create the secret first:
#   kubectl create secret generic shiplab \
#     --from-literal=secret-key="$(python3 -c 'import secrets; print(secrets.token_urlsafe(48))')" \
#     --from-literal=database-url='postgresql://shiplab:PASSWORD@postgres:5432/shiplab' \
#     --from-literal=redis-url='redis://redis:6379/0' \
#     --from-literal=lti-private-key="$(shiplab keys generate)"
#   kubectl apply -f deploy/k8s/shiplab.yaml
# Replicas share nothing but the database and Redis; migrations take a PostgreSQL advisory lock, so
# several pods may start at once. Tokens: kubectl exec deploy/shiplab -- shiplab tokens create ...
apiVersion: apps/v1
kind: Deployment
metadata:
  name: shiplab
  labels: {app: shiplab}
spec:
  replicas: 2
  selector:
    matchLabels: {app: shiplab}
  template:
    metadata:
      labels: {app: shiplab}
    spec:
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
      containers:
        - name: shiplab
          image: shiplab:latest   # built from the repository's Dockerfile
          ports:
            - containerPort: 8000
          env:
            - {name: SHIPLAB_ENV, value: prod}
            - {name: SHIPLAB_BASE_URL, value: "https://lab.example.org"}
            - name: SHIPLAB_SECRET_KEY
              valueFrom: {secretKeyRef: {name: shiplab, key: secret-key}}
            - name: SHIPLAB_DATABASE_URL
              valueFrom: {secretKeyRef: {name: shiplab, key: database-url}}
            - name: SHIPLAB_REDIS_URL
              valueFrom: {secretKeyRef: {name: shiplab, key: redis-url}}
            # every replica signs with the same LTI key (a per-pod key would break launches)
            - name: SHIPLAB_LTI_PRIVATE_KEY
              valueFrom: {secretKeyRef: {name: shiplab, key: lti-private-key}}
          readinessProbe:
            httpGet: {path: /readyz, port: 8000}
            periodSeconds: 5
          livenessProbe:
            httpGet: {path: /healthz, port: 8000}
            periodSeconds: 10
          resources:
            requests: {cpu: 500m, memory: 256Mi}
            limits: {cpu: "2", memory: 1Gi}
          volumeMounts:
            - {name: data, mountPath: /var/lib/shiplab}
      volumes:
        - name: data
          emptyDir: {}   # only scratch: all state is in PostgreSQL/Redis
---
apiVersion: v1
kind: Service
metadata:
  name: shiplab
spec:
  selector: {app: shiplab}
  ports:
    - {port: 80, targetPort: 8000}
